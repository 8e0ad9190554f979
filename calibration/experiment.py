"""Experiment files: the bench measurements a calibration targets (TOML, same schema as assets/paper.toml)."""
from __future__ import annotations

import tomllib
from pathlib import Path

from beans import BeanSpec
from calibration.paper import paper_bean_spec, paper_data


def load_experiment(path: str | Path | None) -> dict:
    """The parsed experiment (the embedded paper data when ``path`` is None).

    Raises ValueError naming the file and the problem for an unreadable or malformed file.
    """
    if path is None:
        return paper_data()
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"experiment file {str(path)!r}: no such file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"experiment file {str(path)!r}: not valid TOML ({exc})") from None
    if "bench" not in data:
        raise ValueError(f"experiment file {str(path)!r}: needs a [bench.*] section (see assets/paper.toml)")
    return data


def require(data: dict, dotted: str, source: str = "experiment"):
    """A value by dotted path, or ValueError naming the missing key."""
    node = data
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            raise ValueError(f"{source}: missing key {dotted!r}")
        node = node[part]
    if isinstance(node, bool) or not isinstance(node, (int, float, list, str, dict)):
        raise ValueError(f"{source}: key {dotted!r} has an unusable value {node!r}")
    return node


def experiment_bean(data: dict) -> BeanSpec:
    """The bean of the experiment: its [bean.size] / [bean.mass] where given, the paper's otherwise."""
    spec = paper_bean_spec()
    size, mass = data.get("bean", {}).get("size", {}), data.get("bean", {}).get("mass", {})
    kwargs = {k: size[k] for k in ("length_mm", "width_mm", "thickness_mm") if k in size}
    kwargs.update({k: mass[k] for k in ("density_kg_m3", "thousand_seed_weight_g") if k in mass})
    for key in ("n_spheres", "mass_source"):
        if key in data.get("bean", {}):
            kwargs[key] = data["bean"][key]
    from dataclasses import replace
    return replace(spec, **kwargs)
