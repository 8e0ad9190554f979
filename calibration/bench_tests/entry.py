"""The shape of a bench test's entry (the registry: calibration/bench_tests/__init__.py; the entries: entries.py)."""
from __future__ import annotations

from dataclasses import dataclass, field

from rigs import RIGS

REGISTRY_FILE = "calibration/bench_tests/entries.py"


@dataclass(frozen=True)
class Information:
    """What one run of a reading says about the bean-bean parameters: the runs that tell a tenth of a
    parameter's box apart at 95 % (a parameter the reading did not resolve is absent), and the reading in words."""

    runs_for_a_tenth: dict[str, int]
    described: str


@dataclass(frozen=True)
class BenchTest:
    """calibration's knowledge of one rig (module docstring). Units: noise as the rig's reading is scaled
    (a log-sd for a log-scale reading, rigs.log_scale; an sd in the reading's unit otherwise); spans in the setup
    key's unit; CPU seconds of one run on one core."""

    rig: str
    lab_noise: dict[str, float]
    condition_spans: dict[str, tuple[float, float]] = field(default_factory=dict)
    diagnosed_parameter: str | None = None
    diagnosed_because: str | None = None   # why the rig's data recalibrate that parameter (diagnose's report says it)
    not_diagnosed: str | None = None
    waves_runs_per_point: int | None = None
    cpu_s_a_run: float | None = None
    information: dict[str, Information] = field(default_factory=dict)

    @property
    def bean_bean(self) -> bool:
        """Whether the rig's beans touch beans (so its readings depend on the bean-bean parameters)."""
        return RIGS[self.rig].bean_bean_contacts

    def check(self) -> None:
        """The entry's own consistency (a programmer's error, raised at import): a rig, a noise for exactly the
        readings a bench takes, a diagnosis parameter or a reason, waves runs and information only where they
        can apply."""
        if self.rig not in RIGS:
            raise ValueError(f"{REGISTRY_FILE}: entry {self.rig!r} names no rig; rigs: {', '.join(sorted(RIGS))}")
        measured = set(RIGS[self.rig].measured_observables())
        if set(self.lab_noise) != measured:
            raise ValueError(f"{REGISTRY_FILE}: {self.rig}: lab_noise must cover exactly its measured readings "
                             f"{sorted(measured)}; got {sorted(self.lab_noise)}")
        if (self.diagnosed_parameter is None) == (self.not_diagnosed is None):
            raise ValueError(f"{REGISTRY_FILE}: {self.rig}: give a diagnosed_parameter or a not_diagnosed reason")
        if (self.diagnosed_parameter is None) != (self.diagnosed_because is None):
            raise ValueError(f"{REGISTRY_FILE}: {self.rig}: a diagnosed_parameter needs its diagnosed_because (why "
                             "the rig's data recalibrate it), and only it")
        if self.diagnosed_parameter is not None and self.diagnosed_parameter.startswith("bean_bean.") \
                and not self.bean_bean:
            raise ValueError(f"{REGISTRY_FILE}: {self.rig}: {self.diagnosed_parameter} on a rig whose beans touch "
                             "no beans")
        if self.waves_runs_per_point is not None and not self.bean_bean:
            raise ValueError(f"{REGISTRY_FILE}: {self.rig}: waves runs per point on a rig without bean-bean contacts")
        if self.information and self.cpu_s_a_run is None:
            raise ValueError(f"{REGISTRY_FILE}: {self.rig}: information without a CPU cost cannot be ranked")
        unknown = set(self.information) - set(RIGS[self.rig].observables)
        if unknown:
            raise ValueError(f"{REGISTRY_FILE}: {self.rig}: information on readings it has not: {sorted(unknown)}")
