"""A verification: fresh runs at a calibrated point against the bench value they should reproduce, one type for
every calibration (bean-steel steps, the paper's bean-bean optima, the waves' point)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

from calibration.data.limits import MAX_VERIFICATION_RUNS
from calibration.stats.rules import SampleSummary, summarize


def runs_for_half_width(values, target_half_width: float, cap: int = MAX_VERIFICATION_RUNS) -> int:
    """Runs the verification needs for a 95 % CI half-width of ``target_half_width`` at the scatter ``values``
    show (t ~ 2 for the sample sizes that matter; at least as many as it has; at most ``cap``). Fewer than two
    values show no scatter: none are asked beyond them."""
    s = summarize(values)
    if s.sd is None or target_half_width <= 0:
        return s.n
    needed = math.ceil((2.0 * s.sd / target_half_width) ** 2)
    return int(min(cap, max(s.n, needed)))


@dataclass(frozen=True)
class Verification:
    """``values`` of ``observable`` from runs with ``seeds`` at ``params``, against the bench's ``bench``.

    The mean, its sd, se and 95 % CI follow the shared rule (``stats.rules.summarize``: None where the runs cannot
    tell, one run or none); ``predicted`` is what the surface or emulator predicted there, with its se.
    """

    bench: float
    values: tuple
    seeds: tuple = ()
    params: dict = field(default_factory=dict)
    observable: str = ""
    predicted: tuple | None = None

    @cached_property
    def summary(self) -> SampleSummary:
        return summarize(self.values)

    @property
    def mean(self) -> float | None:
        return self.summary.mean

    @property
    def sd(self) -> float | None:
        return self.summary.sd

    @property
    def n(self) -> int:
        return self.summary.n

    @property
    def ci95(self) -> tuple[float, float] | None:
        return self.summary.ci95

    @property
    def relative_error(self) -> float:
        """|mean - bench| / |bench|; NaN when no run succeeded."""
        error = self.summary.relative_error(self.bench)
        return math.nan if error is None else error

    def fails(self, allowed_relative_error: float) -> bool:
        """The verification failed: its 95 % CI excludes the bench value *and* its error exceeds the allowed one
        (the paper's own verification error for that test). Either alone is not a failure: a deterministic rig's CI
        is a point that excludes any bench value, and a wide CI holds a bench that the mean misses. No run
        succeeded: failed. One run (no CI): failed when its error exceeds the allowed one."""
        if self.n == 0:
            return True
        outside = self.ci95 is None or not (self.ci95[0] <= self.bench <= self.ci95[1])
        return outside and self.relative_error > allowed_relative_error

    def to_dict(self) -> dict:
        out = {"observable": self.observable, "bench": self.bench, "params": dict(self.params),
               **self.summary.to_dict(), "relative_error": self.relative_error, "values": list(self.values),
               "seeds": list(self.seeds)}
        if self.predicted is not None:
            out["predicted"], out["predicted_se"] = self.predicted
        return out
