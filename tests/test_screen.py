"""diagnose's screen (calibration/diagnosis/screen.py): a candidate that cannot move a rig's conditions gets no
emulators there, and one that acts on no rig is reported with its number, before it costs runs."""
from types import SimpleNamespace

import numpy as np
import pytest

from beans import ContactPair, ContactParams
from calibration import Condition, MeasurementSet
from calibration.diagnosis.emulate import acting_rigs, acts, build_models, screen_candidates
from calibration.diagnosis.fit import fit
from calibration.diagnosis.plan import ModelSpec, make_plan
from calibration.diagnosis.screen import screen_model, shift_bound
from calibration.run.runner import Runner
from calibration.stats.rules import SCREEN_SEEDS
from tests.helpers import SPHERE, TWELVE_BASE


def _obs(seed, value, ok=True):
    return SimpleNamespace(seed=seed, ok=ok, values={"slide_angle_deg": value, "rebound_mm": value})


def test_the_shift_bound_is_exact_for_paired_deterministic_runs_and_wide_for_scattering_ones():
    off = [_obs(s, 20.0) for s in range(3)]
    # Deterministic runs shifted by 0.5 deg at every seed: the bound is the shift itself.
    assert shift_bound(off, [_obs(s, 20.5) for s in range(3)], "slide_angle_deg") == pytest.approx(0.5)
    # Paired shifts 0, 1, 2 (mean 1, sd 1): the bound is 1 + t(0.975, 2) / sqrt(3) = 1 + 4.303 / 1.732.
    on = [_obs(s, 20.0 + s) for s in range(3)]
    assert shift_bound(off, on, "slide_angle_deg") == pytest.approx(1 + 4.3027 / np.sqrt(3), rel=1e-4)
    # A length is compared on the log scale: x1.1 everywhere is a shift of ln 1.1.
    assert shift_bound(off, [_obs(s, 22.0) for s in range(3)], "rebound_mm") == pytest.approx(np.log(1.1))
    # Failed runs are left out; with fewer than two pairs nothing is known (None: the effect is taken to act).
    assert shift_bound(off, [_obs(0, 21.0), _obs(1, 0.0, ok=False), _obs(2, 0.0, ok=False)], "slide_angle_deg") is None


def _slides(loads, angles, start_deg=5.0, rate_deg_s=2.0):
    """A slide set: the measured angles only size each condition's se (0.1 deg here), which the screen needs."""
    conds = [Condition("slide", (("added_load_g", float(g)), ("start_angle_deg", start_deg),
                                 ("tilt_rate_deg_s", rate_deg_s)))
             for g in loads]
    spread = 0.1 * np.sqrt(10) * np.array([-1.0, 1.0] * 5) / np.std([-1.0, 1.0] * 5, ddof=1)
    return MeasurementSet({(c, "slide_angle_deg"): a + spread for c, a in zip(conds, angles)}, "slides")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One run cache for the one-sphere tests: the same slides at the same seeds are simulated once."""
    return tmp_path_factory.mktemp("screen-cache")


def _screened(plan, runner, name):
    return screen_model(plan, runner, ModelSpec.candidate(name))["slide"]


def test_a_one_sphere_slide_feels_cohesion_and_not_air_drag(cache):
    """A one-sphere slider (the cheap stand-in; tilted from 20 deg at 5 deg/s to keep the runs short): at its
    strongest, air drag moves the onset by nothing measurable (the slider is at rest until it goes), cohesion (5
    bean weights: ~3 deg at a 30 g load) by far more than the 0.1 deg se. The screened-out candidate's
    emulators on the rig are the base model's, at no run."""
    params = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.6, 0.45, 0.05))
    plan = make_plan(_slides((0, 30, 100), (24.2, 24.2, 24.2), start_deg=20.0, rate_deg_s=5.0), params,
                     repeats=1, per_axis=3, setup_overrides=SPHERE)
    runner = Runner(cache, jobs=1, progress=False)
    screens = screen_candidates(plan, runner, ["air_drag", "cohesion"])
    drag, cohesion = screens["air_drag"]["slide"], screens["cohesion"]["slide"]
    assert not drag.acts and drag.shift < 0.01
    assert cohesion.acts and cohesion.shift > 10
    assert drag.runs == 2 * SCREEN_SEEDS * 3
    assert not acts(screens["air_drag"]) and acts(screens["cohesion"])
    built = build_models(plan, runner, [ModelSpec.candidate("air_drag")], screens)
    emus, base = built["air_drag"].emulators, built[None].emulators
    assert all(emus[k] is base[k] for k in base)
    assert built["air_drag"].design_points["slide"] == 0
    # The cost estimate counts no emulator runs for it.
    acting = acting_rigs(screens)
    assert plan.planned_runs(["air_drag"], acting) == plan.planned_runs([], acting)


@pytest.mark.slow
def test_the_twelve_sphere_slide_screens_out_what_a_quasi_static_tilt_cannot_feel(tmp_path):
    """The default 12-sphere bean on three loaded slides (0.1 deg se): air drag and viscous rolling resistance
    at their strongest move the onset by less than a measured se (the slider does not roll, and moves only after
    the onset), cohesion and load-dependent friction by many. Before the screen each of the first two cost a
    refined 7 x 7 grid of slide runs (330 a diagnosis, issue 29)."""
    plan = make_plan(_slides((0, 30, 300), (24.2, 24.2, 24.2)), TWELVE_BASE)
    runner = Runner(tmp_path, jobs=2, progress=False)
    for name in ("air_drag", "viscous_rolling_resistance"):
        assert not _screened(plan, runner, name).acts, (name, _screened(plan, runner, name))
    for name in ("cohesion", "load_dependent_friction"):
        s = _screened(plan, runner, name)
        assert s.acts and s.shift > 10, (name, s)


def test_an_effect_screened_out_everywhere_is_fitted_at_zero_strength(cache):
    """compare --with-effect recalibrates an effect's strength; where the screen found it cannot act, the fit
    keeps it at 0 (every strength fits alike there) instead of reporting an arbitrary start."""
    params = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.6, 0.45, 0.05))
    plan = make_plan(_slides((0, 30, 100), (24.2, 24.2, 24.2), start_deg=20.0, rate_deg_s=5.0), params,
                     repeats=1, per_axis=3, setup_overrides=SPHERE)
    model = ModelSpec.candidate("air_drag")
    built = build_models(plan, Runner(cache, jobs=1, progress=False), [model])
    theta, _ = fit(plan, model, built["air_drag"].emulators, {k for k, _ in plan.groups})
    assert theta["effects.air_drag.cd"] == 0.0
