"""Every rule a result is judged by, defined once: cutoffs, thresholds and how a sample's mean is summarised.

Import these; never restate them. Which observables are handled on a log scale, and which are summarised by a
trimmed mean, is the rigs' to declare (``rigs.log_scale``, ``rigs.trimmed``, next to each observable), not a rule
of calibration.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

# Implausibility |z - E f| / sqrt(V_obs + V_emulator + V_run) above this rules a parameter point out (history
# matching: Vernon, Goldstein & Bower 2010; hmer's sequential_imp) and marks a compared condition as a failure.
IMPLAUSIBILITY_CUTOFF = 3.0

# A chi-square gap this wide between two candidates' fits of the same measurements (a likelihood ratio of 10,
# exp(4.6 / 2)): one explains them clearly better (diagnose's verdict, recommend's ranking).
CLEARLY_BETTER_CHI2 = 4.6

# The chance that noise alone names any effect in a diagnosis (shared by the candidates tested: Bonferroni).
FAMILY_ALPHA = 0.01
# A recalibrated model whose chi-square has a p-value at or below this does not fit its measurements.
FIT_P_MIN = 0.01
# compare: a trend of the relative residuals against a condition variable counts at p below TREND_ALPHA; the bench's
# and the model's scatters differ at p below SCATTER_ALPHA (two-sided F test).
TREND_ALPHA = 0.05
SCATTER_ALPHA = 0.01

# A named effect whose held-out misfit (the held-out error beyond what the noise explains: no model can remove the
# noise's part) is still above this share of the base model's is named but not yet confirmed: diagnose then
# recommends the condition where it and the base model disagree most (issue 29 item 5: at 6 heights x 10 drops a
# named restitution law cut the held-out error only 30.0 -> 23.9 %, its misfit beyond noise by 29 %).
CONFIRMED_MISFIT_SHARE = 0.5

# diagnose's screen (diagnosis/screen.py): seeds of each measured condition at the base values and at a candidate's
# strongest setting; a candidate acts on a rig when the 95 % bound on its shifts there, in the uncertainty a fit
# gives each condition and summed in quadrature, reaches SCREEN_MIN_SHIFT (below it no chi-square moves by 1).
SCREEN_SEEDS = 3
SCREEN_MIN_SHIFT = 1.0

# Every confidence interval reported is two-sided 95 %: the Student-t quantile 0.975, and the normal one where the
# scatter is known (a figure's bars, a margin between two runs).
CI_QUANTILE = 0.975
Z_95 = 1.96


@dataclass(frozen=True)
class SampleSummary:
    """A sample's mean and its uncertainty. One answer for one value: ``sd``, ``se`` and ``ci95`` are None (one
    replicate says nothing of the scatter), never NaN or 0; an empty sample has ``mean`` None too."""

    mean: float | None
    sd: float | None
    se: float | None
    n: int
    ci95: tuple[float, float] | None

    def relative_error(self, reference: float) -> float | None:
        """|mean - reference| / |reference| (None without a mean)."""
        return None if self.mean is None else abs(self.mean - reference) / abs(reference)

    def to_dict(self) -> dict:
        return {"mean": self.mean, "sd": self.sd, "se": self.se, "n": self.n,
                "ci95": None if self.ci95 is None else list(self.ci95)}


def summarize(values) -> SampleSummary:
    """Mean, sample sd (ddof 1), standard error of the mean and the 95 % Student-t interval of the mean."""
    v = np.asarray(values, float).ravel()
    n = len(v)
    if n == 0:
        return SampleSummary(None, None, None, 0, None)
    mean = float(v.mean())
    if n < 2:
        return SampleSummary(mean, None, None, 1, None)
    sd = float(v.std(ddof=1))
    se = sd / math.sqrt(n)
    half = float(stats.t.ppf(CI_QUANTILE, n - 1)) * se
    return SampleSummary(mean, sd, se, n, (mean - half, mean + half))


def rms_relative(errors) -> float | None:
    """The RMS of relative errors, over those that exist: a relative error against a measured mean of 0 (a bean
    that did not bounce: legal data) is undefined and left out; None when none exists."""
    defined = np.array([e for e in errors if e is not None and math.isfinite(e)], float)
    return float(np.sqrt(np.mean(defined ** 2))) if len(defined) else None


def standard_error(values) -> float | None:
    """The standard error of a sample's mean (sd / sqrt(n)); None for fewer than two values."""
    return summarize(values).se


# A sample of runs that catch (a bean stopped for a moment by a bed bean: rigs.trimmed) is summarised by its mean with
# this share of its runs cut from each end (Wilcox's 20 % trimmed mean; Yuen's standard error). Measured on virtual
# lab 1 (2026-12-25, docs/waves.md "Catching runs"): 1-3 of 10 bed rolls +4-7 % slow, 1-3 of 30 sleds +10-20 deg
# late; the waves' emulators of the plain means were widened 4.2x and 6.2x by the catches' count noise.
TRIM_SHARE = 0.2


def trimmed_mean_and_se(values) -> tuple[float | None, float | None]:
    """(The mean of the runs left when floor(TRIM_SHARE n) are cut from each end, its standard error) by Yuen
    (1974): the winsorized sample's sum of squares (n - 1) s_w^2 over h (h - 1), h the runs kept. A sample too
    small to cut one run from each end (n < 5) is summarised as ``summarize`` does: its mean, sd / sqrt(n).
    se None for one value."""
    v = np.sort(np.asarray(values, float).ravel())
    n = len(v)
    g = int(math.floor(TRIM_SHARE * n))
    if g == 0:
        s = summarize(v)
        return s.mean, s.se
    h = n - 2 * g
    winsorized = np.clip(v, v[g], v[n - g - 1])
    return float(v[g:n - g].mean()), float(math.sqrt((n - 1) * winsorized.var(ddof=1) / (h * (h - 1))))
