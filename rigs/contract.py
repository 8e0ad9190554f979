"""The rig contract every bench test follows, and a check that any rig can be run through.

A rig is a frozen dataclass whose fields are the bench setup (heights, angles, sizes, counts); the unknowns
go to ``run(params, seed=...)``, which is pure: the same setup, params and seed give identical numbers, so
runs can be cached and run anywhere.
"""
from __future__ import annotations

import dataclasses
import math
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import ClassVar

from beans.coefficients import UnrepresentableContact
from beans.materials import ContactParams


def package_version() -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("beancal")
    except PackageNotFoundError:  # running from a source tree that was never installed
        return "0+unknown"


class SimulationFailure(Exception):
    """A run that did not produce a trustworthy number (NaN, bean left the world, energy rising, ...)."""


@dataclass(frozen=True)
class Observation:
    """What one run of a rig measured, with everything needed to reproduce it."""

    rig: str
    values: dict
    params: dict
    seed: int
    setup: dict
    version: str
    status: str = "ok"
    reason: str = ""
    metadata: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Bounds:
    """What a bench could have measured of one observable: ``low`` to ``high``, each end open or closed, and why."""

    low: float
    high: float
    why: str
    low_open: bool = False
    high_open: bool = False
    count: bool = False       # a count of beans: a whole number

    def violation(self, value: float) -> str | None:
        """None when ``value`` lies within; else the bound it breaks, in words."""
        if self.count and value != round(value):
            return f"must be a whole number ({self.why}: a count)"
        below = value <= self.low if self.low_open else value < self.low
        above = value >= self.high if self.high_open else value > self.high
        if not (below or above):
            return None
        lo = f"{'>' if self.low_open else '>='} {self.low:g}"
        hi = f"{'<' if self.high_open else '<='} {self.high:g}"
        return f"must be {lo} and {hi} ({self.why})"


def _plain(value):
    if dataclasses.is_dataclass(value):
        return {k: _plain(v) for k, v in dataclasses.asdict(value).items()}
    return value


class Rig(ABC):
    """Base of every rig. Subclasses are frozen dataclasses of setup fields and implement ``_simulate``."""

    name: ClassVar[str]
    observables: ClassVar[tuple[str, ...]]
    # Observables that are positive and scatter in proportion to their size (heights, distances): every mean, its
    # standard error, emulator and lab noise treats them on a log scale (relative errors). Angles are additive.
    log_scale_observables: ClassVar[frozenset[str]] = frozenset()
    # Observables whose runs catch in this rig (a bean or sled held a moment by a bed bean: a few runs far slow or
    # late, a heavy tail on one side): every mean the waves match and emulate of them is the trimmed mean
    # (calibration.stats.rules.trimmed_mean_and_se). The rig's, not the observable's: a sled on a bed catches, a
    # bean on the paper's steel plate does not, and the steel slide keeps the paper's mean.
    trimmed_observables: ClassVar[frozenset[str]] = frozenset()
    # Whether beans touch beans in this rig, so its observables depend on the bean-bean parameters (the ones
    # `calibrate bean` fits); the bean-steel rigs leave them unused.
    bean_bean_contacts: ClassVar[bool] = False
    # What each observable is, as a lab would measure it, with its unit (`beancal run --help` lists them).
    observable_help: ClassVar[dict[str, str]] = {}

    # What the bench reads directly is the first observable; the others are derived from it (eq. 7's restitution
    # from the rebound) unless a rig says otherwise. Measurement files give these.
    @classmethod
    def measured_observables(cls) -> tuple[str, ...]:
        return cls.observables[:1]

    def measurement_bounds(self) -> dict[str, Bounds]:
        """{observable: Bounds} of what a bench with this setup could measure (measurement files are checked
        against them before anything runs); an observable without an entry has no bound beyond being finite."""
        return {}

    def sped_up_for(self, params: ContactParams) -> "Rig":
        """A rig that reads the same for ``params`` in less simulation (a model's runs take it; a virtual lab
        keeps the bench's setup). Only rigs whose reading is tested to be independent of the change override
        it: the tilting plate starts near the onset Coulomb predicts (SlideRig.near_onset)."""
        return self

    def setup(self) -> dict:
        """The bench setup as plain data (nested dataclasses become dicts)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}

    def _prepare(self, params: ContactParams, *, bean_bean_contacts: bool = False):
        """(bean model, per-body coefficients, effects) for ``params``: what every rig needs before it builds its
        world (``World(settings, effects=effects)``). Bean-bean contacts need their own coefficient solve."""
        from beans import build_bean_model, solve_body_coefficients
        from beans.effects import build_effects
        model = build_bean_model(self.bean)
        coeffs = solve_body_coefficients(params, model.rolling_radius_m, bean_bean_contacts=bean_bean_contacts)
        return model, coeffs, build_effects(params.effect_values())

    @abstractmethod
    def _simulate(self, params: ContactParams, seed: int) -> tuple[dict, dict]:
        """Return (values, metadata) or raise SimulationFailure with the reason."""

    def run(self, params: ContactParams, *, seed: int) -> Observation:
        if not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seed = {seed!r}: must be an integer >= 0")
        start = time.perf_counter()
        common = dict(rig=self.name, params=params.as_dict(), seed=seed, setup=self.setup(),
                      version=package_version())
        try:
            values, metadata = self._simulate(params, seed)
        except SimulationFailure as failure:
            return Observation(values={}, status="failed", reason=str(failure),
                               metadata={"wall_s": time.perf_counter() - start}, **common)
        except UnrepresentableContact as limit:
            return Observation(values={}, status="failed", reason=f"not representable in PyBullet: {limit}",
                               metadata={"wall_s": time.perf_counter() - start}, **common)
        from beans.effects import build_effects
        for effect in build_effects(params.effect_values()):
            values = effect.reads(self.name, values)  # measurement effects: the bench's reading of the result
        bad = [k for k, v in values.items() if not math.isfinite(v)]
        if bad:
            return Observation(values={}, status="failed", reason=f"non-finite observables: {', '.join(bad)}",
                               metadata={"wall_s": time.perf_counter() - start}, **common)
        metadata = dict(metadata, wall_s=time.perf_counter() - start)
        return Observation(values=values, metadata=metadata, **common)


def check_rig(rig: Rig, params: ContactParams, seeds=(0, 1)) -> list[Observation]:
    """Run a rig through the contract; raise AssertionError naming what broke.

    Checks: name and observables declared; each run succeeds with every declared observable present and
    finite; the same seed twice gives identical values; the observation records params, seed, setup and
    version.
    """
    assert isinstance(getattr(rig, "name", None), str) and rig.name, "rig must declare a name"
    assert rig.observables, f"{rig.name}: rig must declare its observables"
    out = []
    for seed in seeds:
        first = rig.run(params, seed=seed)
        assert first.ok, f"{rig.name}: seed {seed} failed: {first.reason}"
        missing = set(rig.observables) - set(first.values)
        assert not missing, f"{rig.name}: observables missing: {sorted(missing)}"
        assert all(math.isfinite(v) for v in first.values.values()), f"{rig.name}: non-finite values"
        again = rig.run(params, seed=seed)
        assert again.values == first.values, f"{rig.name}: seed {seed} is not deterministic: {first.values} != {again.values}"
        assert first.seed == seed and first.params == params.as_dict() and first.setup == rig.setup()
        assert first.version, f"{rig.name}: observation lacks the package version"
        out.append(first)
    return out
