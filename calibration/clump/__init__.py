"""The bean model stage (``beancal bean``): the sphere clump fitted to a bean, its quality and both masses.

``bean_report(assignments)`` fits the clump for the paper's bean with ``bean.*`` keys changed; its rendering is
``render.format_bean_model`` (text) and ``figures.clump_figure`` (the clump over the measured ellipsoid).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from beans import BeanModel, build_bean_model
from calibration.data.setups import build
from rigs.contract import package_version


@dataclass(frozen=True)
class BeanReport:
    """A fitted bean model and what ``beancal bean`` reports of it."""

    model: BeanModel = field(repr=False)
    figure: str | None = None

    def to_dict(self) -> dict:
        m = self.model
        out = {"bean": m.spec.as_dict(), "clump_fit": m.fit.quality(), "mass": m.mass_report(),
               "spheres": {"centres_mm": [list(c) for c in m.fit.clump.centres_mm],
                           "radii_mm": list(m.fit.clump.radii_mm)},
               "version": package_version()}
        if self.figure is not None:
            out["figure"] = self.figure
        return out


def bean_report(assignments: dict[str, str], figure: str | None = None) -> BeanReport:
    """The clump for the paper's bean with ``bean.*`` keys (raw text values) changed; with ``figure``, the clump
    figure written there. ValueError names a key that is not ``bean.*`` or a bad value."""
    bad = [k for k in assignments if not k.startswith("bean.")]
    if bad:
        raise ValueError(f"unknown key {bad[0]!r} for beancal bean; only bean.* keys are allowed")
    rig, _ = build("drop", assignments)
    model = build_bean_model(rig.bean)
    if figure:
        from calibration.clump.figures import clump_figure
        clump_figure(model, figure)
    return BeanReport(model, figure)


__all__ = ["BeanReport", "bean_report"]
