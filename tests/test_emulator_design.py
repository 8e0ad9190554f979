"""Where a diagnosis's emulator runs go (calibration/diagnosis/emulators.py), on a stand-in runner: no physics,
so the design's bookkeeping is tested exactly, in seconds (the GP fits)."""
import math

import numpy as np

from beans import ContactPair, ContactParams
from calibration import Condition, MeasurementSet
from calibration.diagnosis.emulators import rig_emulators
from calibration.diagnosis.plan import ModelSpec, make_plan
from rigs.contract import Observation

EXACT = Condition("roll", (("incline_deg", 30.0), ("release_mm", 25.0)))
EXACT_TOO = Condition("roll", (("incline_deg", 30.0), ("release_mm", 100.0)))
SCATTERED = Condition("roll", (("incline_deg", 15.0), ("release_mm", 50.0)))


class _StandInRunner:
    """Answers a roll spec without simulating: 4 x release / (1 + rolling friction) mm, exact, and at the 50 mm
    release with a 7 % scatter that depends on the seed alone (common random numbers)."""

    def __init__(self):
        self.specs = []

    def run(self, specs, label=None):
        self.specs.extend(specs)
        observations = []
        for s in specs:
            mu_r = s.params["bean_steel.rolling_friction"]
            value = 4.0 * s.setup["release_mm"] / (1.0 + mu_r)
            if s.setup["release_mm"] == 50.0:
                value *= 1.0 + 0.07 * math.sin(12.9898 * (s.seed + 1))
            observations.append(Observation("roll", {"roll_distance_mm": value}, s.params, s.seed, s.setup, "test"))
        return _Runs(specs, observations)


class _Runs:
    def __init__(self, specs, observations):
        self.specs, self.observations = specs, observations

    def at(self, point):
        return [o for s, o in zip(self.specs, self.observations) if s.point == point]


def test_seeds_go_only_to_the_condition_that_scatters():
    """A 7-roll set had one incline scattering 14 % and six exact; seeding every condition alike gave each exact
    run 8 identical copies (576 of load-dependent friction's 1127 runs were copies, docs/diagnosis-rates.md). Measured means
    known to ~1 % ask for (3 x 7 % / 1 %)^2 seeds at the scattered condition, capped at the budget of 8; the
    exact conditions keep 2 at the ends of the line (which say they are exact) and 1 elsewhere (a copy of an exact
    run teaches nothing). Base model: 7 points on its line, so 2 x (2 x 2 + 5 x 1) + 7 x 8 runs."""
    base = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.5, 0.45, 0.05))
    spread = 1 + 0.01 * math.sqrt(10) * np.array([-1.0, 1.0] * 5)      # se of the mean 1 %
    meas = MeasurementSet({(EXACT, "roll_distance_mm"): 95.0 * spread, (EXACT_TOO, "roll_distance_mm"): 380.0 * spread,
                           (SCATTERED, "roll_distance_mm"): 190.0 * spread}, "stand-in rolls")
    plan = make_plan(meas, base, repeats=2, per_axis=4)
    runner = _StandInRunner()
    made = rig_emulators(plan, runner, ModelSpec(None, {}), "roll")
    per = {}
    for s in runner.specs:
        point = round(s.params["bean_steel.rolling_friction"], 9)
        per.setdefault(s.setup["release_mm"], {}).setdefault(point, set()).add(s.seed)
    ends = min(per[25.0]), max(per[25.0])
    for release in (25.0, 100.0):
        assert {p: seeds for p, seeds in per[release].items() if p in ends} == dict.fromkeys(ends, {0, 1})
        assert {p: seeds for p, seeds in per[release].items() if p not in ends} == dict.fromkeys(
            set(per[release]) - set(ends), {0})
    assert all(seeds == set(range(8)) for seeds in per[50.0].values()) and len(per[50.0]) == 7
    assert made.runs == len(runner.specs) == 2 * (2 * 2 + 5 * 1) + 7 * 8 and made.repeats == 8
    assert made.design_points == 7


def test_a_reading_costs_no_planned_runs():
    """The cost a diagnosis announces before its runs: a reading effect's emulators are the base model's read
    (emulators.read_emulators), so the offset and the scale add nothing, where a physical effect adds its
    4 x 4 grid at every condition (16 x 3 drops x 2 seeds at first, x 8 at most)."""
    base = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.5, 0.45, 0.05))
    drops = [Condition("drop", (("drop_height_mm", h),)) for h in (120.0, 400.0, 700.0)]
    meas = MeasurementSet({(c, "rebound_mm"): np.array([20.0, 22.0, 18.0]) for c in drops}, "stand-in drops")
    plan = make_plan(meas, base, repeats=2, per_axis=4)
    assert plan.planned_runs(["rebound_reading_offset", "rebound_reading_scale"]) == plan.planned_runs([])
    first, most = plan.planned_runs([])
    assert plan.planned_runs(["velocity_dependent_restitution"]) == (first + 16 * 3 * 2, most + 16 * 3 * 8)


def test_exact_conditions_carry_no_correlation_from_rounding():
    """Two seeds of a 12-sphere roll agree to ~1e-10 of the distance (the engine's rounding). Normalised, such
    deviations had become correlations of 0.43-0.88 between exact rolls, and a base model's chi-square 16.5 where
    its emulators' own errors gave 3.3 (docs/diagnosis-rates.md "Runs where they can matter"). Exact conditions keep identity
    rows; two conditions that scatter with the seed keep their measured correlation (built as one seed's
    relative scatter at both, so close to 1)."""
    from calibration.diagnosis.emulators import seed_correlation

    def run(value, seed):
        return Observation("roll", {"roll_distance_mm": value}, {}, seed, {}, "test")

    second_scattered = Condition("roll", (("incline_deg", 15.0), ("release_mm", 75.0)))
    keys = [(c, "roll_distance_mm") for c in (EXACT, EXACT_TOO, SCATTERED, second_scattered)]
    runs = {}
    for j in range(4):
        for seed in range(4):
            rounding, scatter = 1e-10 * (seed - 1.5), 0.05 * math.sin(12.9898 * (seed + 1))
            values = (100.0 + j) * (1 + rounding), (400.0 + j) * (1 + rounding), \
                     (200.0 + j) * (1 + scatter), (150.0 + j) * (1 + scatter)
            for (cond, _), v in zip(keys, values):
                runs.setdefault((j, cond), []).append(run(v, seed))
    corr = seed_correlation(keys, 4, runs)
    assert np.array_equal(corr[:2], np.eye(4)[:2]) and np.array_equal(corr[:, :2], np.eye(4)[:, :2])
    assert corr[2, 3] == corr[3, 2] > 0.99
