"""A verification: fresh runs at a calibrated point against the bench value they should reproduce, one type for
every calibration (bean-steel steps, the paper's bean-bean optima, the waves' point)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

from calibration.stats.rules import SampleSummary, summarize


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

    def to_dict(self) -> dict:
        out = {"observable": self.observable, "bench": self.bench, "params": dict(self.params),
               **self.summary.to_dict(), "relative_error": self.relative_error, "values": list(self.values),
               "seeds": list(self.seeds)}
        if self.predicted is not None:
            out["predicted"], out["predicted_se"] = self.predicted
        return out
