"""The diagnosis's results, typed and frozen, made where they are computed: a model's fit and held-out score
(``Score``, fit.score), the base model recalibrated (``BaseFit``) and each candidate's row (``CandidateRank``) of
the ranking (``Ranking``, ranking.rank_candidates). Renderers, figures, recommend and the report take these;
``to_dict`` is the edge (JSON, the command's --json)."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from scipy import stats


@dataclass(frozen=True)
class HeldOut:
    """One condition left out and predicted from the fit to the others."""

    rig: str
    condition: str
    observable: str
    measured: float
    predicted_heldout: float
    relative_error: float
    noise_relative_sd: float


@dataclass(frozen=True)
class Score:
    """A model fitted to every measured condition, and its leave-one-condition-out held-out error (fit.score).
    ``null_chi2``: a candidate's fit with its strength held at 0 on its own emulators (None for the base model);
    ``at_null``: its best strength is that null."""

    effect: str | None
    theta: dict
    params: dict
    chi2: float
    n: int
    k: int
    null_chi2: float | None
    at_null: bool
    heldout_error: float
    heldout_misfit: float
    heldout: tuple[HeldOut, ...]
    heldout_error_by_rig: dict

    @property
    def bic(self) -> float:
        return self.chi2 + self.k * math.log(self.n)

    @property
    def fit_p_value(self) -> float:
        """The chi-square's p on n - k degrees of freedom (at least one)."""
        return float(stats.chi2.sf(self.chi2, max(self.n - self.k, 1)))


@dataclass(frozen=True)
class BaseFit:
    """The base model recalibrated on the measurements."""

    params: dict
    chi2: float
    dof: int
    p_value: float
    heldout_error: float
    heldout_misfit: float
    heldout_error_by_rig: dict
    heldout: tuple[HeldOut, ...]

    @classmethod
    def of(cls, s: Score) -> BaseFit:
        dof = max(s.n - s.k, 1)
        return cls(params=s.params, chi2=s.chi2, dof=dof, p_value=float(stats.chi2.sf(s.chi2, dof)),
                   heldout_error=s.heldout_error, heldout_misfit=s.heldout_misfit,
                   heldout_error_by_rig=s.heldout_error_by_rig, heldout=s.heldout)

    def to_dict(self) -> dict:
        return {"params": self.params, "chi2": self.chi2, "dof": self.dof, "p_value": self.p_value,
                "heldout_error": self.heldout_error, "heldout_misfit": self.heldout_misfit,
                "heldout_error_by_rig": self.heldout_error_by_rig, "heldout": [asdict(h) for h in self.heldout]}


@dataclass(frozen=True)
class CandidateRank:
    """One candidate in the ranking: its recalibrated parameters, held-out errors (its own and the base model's),
    its fit's p, its likelihood ratio against its own nested null (``lr``; ``chi2_nested`` = the base model's
    chi-square less it, what the ranking sorts by), delta BIC, the boundary LR p-value and the held-out misfit's
    reduction. ``note``: why it was not scored (screened out: it cannot act on these tests)."""

    effect: str
    params: dict
    heldout_error_base: float
    heldout_error: float
    heldout_misfit: float
    heldout_error_by_rig: dict
    heldout_misfit_base: float
    fit_p_value: float
    delta_bic: float
    p_value: float
    chi2: float
    null_chi2: float | None
    lr: float
    at_null: bool
    chi2_nested: float
    heldout: tuple[HeldOut, ...]
    reduction: float
    note: str | None = None

    @property
    def acts(self) -> bool:
        """Whether the screen let it be scored (it can move a measured condition)."""
        return self.note is None

    def to_dict(self) -> dict:
        out = {k: v for k, v in asdict(self).items() if k != "note"}
        out["heldout"] = [asdict(h) for h in self.heldout]
        if self.note is not None:
            out["note"] = self.note
        return out


@dataclass(frozen=True)
class Ranking:
    """The verdict and what it rests on: the ranked candidates (best first), the base model's fit, the candidates
    an ambiguous verdict is between, and the settings and screens of the run (ranking.py)."""

    verdict: str
    best: str | None
    ranking: tuple[CandidateRank, ...]
    base: BaseFit
    ambiguous_between: tuple[str, ...] = ()
    settings: dict = field(default_factory=dict)

    def candidate(self, name: str) -> CandidateRank:
        return next(r for r in self.ranking if r.effect == name)
