"""Shared set-ups of the test suite and the benchmarks (one definition each): the one-sphere look-alike lab of
the diagnosis tests, the 12-sphere labs' condition designs, and the synthetic generators of the statistical
tests. Tests import it as ``tests.helpers``; benchmarks, run from the repository root as ``python -m bench.NAME``,
import it the same way."""
import numpy as np

from beans import ContactPair, ContactParams
from calibration import Condition, Runner, diagnose, fake_lab
from calibration.bean_bean.presets import PRESETS, SMOKE_REPOSE
from calibration.diagnosis import DEFAULT_NOISE

# -- the one-sphere look-alike set: a deterministic bean, so the lab's scatter is its noise model alone -------
SPHERE = {"bean.length_mm": 6.0, "bean.width_mm": 6.0, "bean.thickness_mm": 6.0, "bean.n_spheres": 1,
          "time_step_s": 2.5e-4}
BASE = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.6, 0.45, 0.05))
CANDIDATES = ["velocity_dependent_restitution", "viscous_rolling_resistance", "air_drag", "cohesion",
              "load_dependent_friction"]
DROPS = [Condition("drop", (("drop_height_mm", float(h)),)) for h in (100, 250, 400, 550, 700)]
ROLLS = [Condition("roll", (("incline_deg", float(b)), ("release_mm", float(s))))
         for s, b in ((25, 30), (50, 30), (75, 30), (100, 30), (50, 15), (50, 45))]


def one_sphere_lab(truth, conditions, repeats, seed, cache):
    meas = fake_lab(truth, conditions, Runner(cache, jobs=2, progress=False), repeats=repeats,
                    noise=DEFAULT_NOISE, seed=seed, setup_overrides=SPHERE)
    assert meas.failed_runs == 0
    return meas


def diagnose_one_sphere(meas, cache):
    return diagnose(meas, BASE, Runner(cache, jobs=2, progress=False), candidates=CANDIDATES, repeats=1, per_axis=4,
                    seed=0, setup_overrides=SPHERE)


# -- tiny heaps for the pipelines' structural tests ------------------------------------------------------------
# The package's smoke preset (calibration/paper/bean.py says why 30 beans and one photo).
TINY_REPOSE = SMOKE_REPOSE
TINY = PRESETS["smoke"]
STEEL = {"bean_steel.restitution": 0.4826, "bean_steel.static_friction": 0.449, "bean_steel.rolling_friction": 0.0715}
STEEL_KEYS_ALL = tuple(STEEL)


# -- the 12-sphere labs' designs (bench/bench_diagnose_bean.py and tests/test_recommend.py) ----------------------
TWELVE_BASE = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.47, 0.45, 0.09))
# Where beans touch beans (the silo: tests/test_hopper.py, bench_diagnose_bean's silo cases): the paper's
# bean-bean values and a bean-steel set from the paper's calibration.
SILO_PARAMS = ContactParams(ContactPair(0.39, 0.53, 0.092), ContactPair(0.4826, 0.449, 0.0715))
TWELVE_DROPS = [Condition("drop", (("drop_height_mm", float(h)),)) for h in (120, 250, 400, 550, 700)]
TWELVE_ROLLS = [Condition("roll", (("incline_deg", float(b)), ("release_mm", float(s))))
                for s, b in ((25, 30), (50, 30), (75, 30), (100, 30), (50, 15), (50, 45))]
# Slides with weights laid on the carrier (0-300 g on a 5 g slider: load per contact x60), from 5 deg at 2 deg/s.
TWELVE_SLIDES = [Condition("slide", (("added_load_g", float(g)), ("start_angle_deg", 5.0), ("tilt_rate_deg_s", 2.0)))
                 for g in (0, 10, 30, 100, 300)]


# -- a heap-like function with a known answer (history matching) ---------------------------------------------
NAMES = ("a", "b", "c")
BOUNDS = np.array([[0.3, 0.6], [0.3, 0.6], [0.05, 0.13]])
SLOPE = np.array([10.0, 15.0, 5.0])  # deg per box width: b matters most, c least


def noisy_angle(noise_sd, seed):
    rng = np.random.default_rng(seed)

    def mean(points):
        unit = (np.asarray(points) - BOUNDS[:, 0]) / (BOUNDS[:, 1] - BOUNDS[:, 0])
        return 20.0 + unit @ SLOPE

    def simulate(points, wave):
        return list(mean(points) + rng.normal(0, noise_sd, len(points)))
    return mean, simulate


# -- compare's trend test: records drawn from a model with common seeds --------------------------------------
def trend_records(rng, ratio, seed_sd=0.3, own_sd=0.05, meas_sd=0.02, runs=10, reps=10,
                  heights=(120.0, 250.0, 400.0, 550.0, 700.0)):
    """Records as compare makes them, drawn from a model whose runs share each seed's luck at every height (a
    log-normal factor of sd ``seed_sd``, plus ``own_sd`` of their own) and a bench whose mean at height h is
    ``ratio(h)`` x the model's, with independent replicates of sd ``meas_sd``. bench/bench_trend_test.py draws
    its records here too."""
    luck = rng.normal(0, seed_sd, runs)
    recs = []
    for h in heights:
        sim = 0.2 * h * np.exp(luck + rng.normal(0, own_sd, runs))
        meas = 0.2 * h * ratio(h) * np.exp(rng.normal(0, meas_sd, reps))
        recs.append({"condition": {"drop_height_mm": h},
                     "measured_mean": meas.mean(), "measured_se": meas.std(ddof=1) / np.sqrt(reps),
                     "simulated_mean": sim.mean(), "simulated_se": sim.std(ddof=1) / np.sqrt(runs),
                     "simulated_runs": [[seed, float(v)] for seed, v in enumerate(sim)]})
    return recs


def unpaired(recs):
    """The same records with every condition's runs under seeds of their own: the runs taken as independent."""
    return [{**r, "simulated_runs": [[1000 * i + s, v] for s, v in r["simulated_runs"]]} for i, r in enumerate(recs)]


# -- typed diagnosis results built by hand (renderers' and recommend's rules tested on chosen numbers) ----------
def rank_row(effect: str, **fields):
    """A CandidateRank with the given fields and neutral defaults for the rest (an acting candidate, no misfit)."""
    from calibration.diagnosis.results import CandidateRank
    defaults = dict(params={}, heldout_error_base=0.1, heldout_error=0.1, heldout_misfit=0.0, heldout_error_by_rig={},
                    heldout_misfit_base=0.0, fit_p_value=0.5, delta_bic=0.0, p_value=1.0, chi2=1.0, null_chi2=1.0,
                    lr=0.0, at_null=False, chi2_nested=1.0, heldout=(), reduction=0.0, note=None)
    return CandidateRank(effect=effect, **{**defaults, **fields})


def base_fit(**fields):
    from calibration.diagnosis.results import BaseFit
    defaults = dict(params={}, chi2=1.0, dof=4, p_value=0.5, heldout_error=0.1, heldout_misfit=0.0,
                    heldout_error_by_rig={}, heldout=())
    return BaseFit(**{**defaults, **fields})


def ranking_of(verdict: str, rows, *, best=None, base=None, between=(), settings=None):
    from calibration.diagnosis.results import Ranking
    return Ranking(verdict=verdict, best=best, ranking=tuple(rows), base=base or base_fit(),
                   ambiguous_between=tuple(between), settings=settings or {})


def report_of(ranked, **fields):
    """A DiagnosisReport of a Ranking, with the report's own fields (where_it_fails, recommendation, ...)."""
    from calibration.diagnosis.diagnose import DiagnosisReport
    return DiagnosisReport(verdict=ranked.verdict, best=ranked.best, ranking=ranked.ranking, base=ranked.base,
                           ambiguous_between=ranked.ambiguous_between, settings=ranked.settings, **fields)
