"""Single-factor calibration: curve fitting and inversion, and recovery of a known synthetic truth."""
import math

import numpy as np
import pytest

from beans import BeanSpec, ContactPair, ContactParams
from calibration.cli import main
from calibration.data.experiment import Experiment
from calibration.paper.steel import calibrate_steel
from calibration.run.runner import Runner
from calibration.stats.curve_root import fit_quadratic, invert_quadratic
from rigs import DropRig, RollRig, SlideRig


def test_fit_quadratic_recovers_paper_eq8():
    x = np.linspace(0.3, 0.6, 7)
    coeffs, r2 = fit_quadratic(x, 332.952 * x ** 2 + 14.9 * x - 1.827)
    assert coeffs == pytest.approx([332.952, 14.9, -1.827], rel=1e-9) and r2 == pytest.approx(1.0)


def test_invert_paper_eq8_and_eq11():
    # The paper: 71 mm into eq. (8) gives 0.445 (exactly 0.4458: the paper truncates, hence 0.001);
    # 237.2 mm into eq. (11) gives 0.091 (0.09102).
    value, status, _ = invert_quadratic([332.952, 14.9, -1.827], 71.0, 0.3, 0.6)
    assert status == "ok" and value == pytest.approx(0.445, abs=0.001)
    value, status, _ = invert_quadratic([28350, -8441.86, 770.72], 237.2, 0.06, 0.12)
    # eq. (11) turns at 0.149, outside [0.06, 0.12]: monotonic there, one root.
    assert status == "ok" and value == pytest.approx(0.091, abs=0.0005)


def test_invert_reports_outside_with_a_range():
    value, status, message = invert_quadratic([332.952, 14.9, -1.827], 200.0, 0.3, 0.6)
    assert value is None and status == "outside" and "try the range" in message


def test_invert_reports_a_turning_curve():
    value, status, message = invert_quadratic([-100.0, 90.0, 0.0], 19.0, 0.2, 0.8)  # turns at 0.45
    assert value is None and status == "not_monotonic" and "0.45" in message


def test_recovers_a_known_synthetic_truth():
    """Measurements simulated with known parameters, then calibrated: the truth must come back.

    A one-sphere bean keeps every rig deterministic, so the tolerances are those of the quadratic
    curves alone (4 levels over each range): the drop's e^2 H is exactly quadratic, the slide's atan(mu)
    and the roll's ~1/mu_r are not, hence 0.01 on restitution and friction and 3 % on rolling friction.
    """
    sphere = BeanSpec(length_mm=6.0, width_mm=6.0, thickness_mm=6.0, n_spheres=1)
    truth = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.5, 0.4, 0.05))
    measured = {
        "rebound_mm": DropRig(bean=sphere, drop_height_mm=100.0).run(truth, seed=7).values["rebound_mm"],
        "slide_angle_deg": SlideRig(bean=sphere, start_angle_deg=15.0).run(truth, seed=7).values["slide_angle_deg"],
        "roll_distance_mm": RollRig(bean=sphere).run(truth, seed=7).values["roll_distance_mm"],
    }
    data = {"bean": {"size": {"length_mm": 6.0, "width_mm": 6.0, "thickness_mm": 6.0}, "n_spheres": 1},
            "bench": {"drop": {"drop_height_mm": 100.0, "rebound_mm": measured["rebound_mm"]},
                      "slide": {"slide_angle_deg": measured["slide_angle_deg"]},
                      "roll": {"incline_deg": 30.0, "release_mm": 50.0,
                               "roll_distance_mm": measured["roll_distance_mm"]}}}
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as tmp:
        result = calibrate_steel(
            Experiment(data), Runner(Path(tmp), jobs=1, progress=False),
            rig_overrides={"slide": {"start_angle_deg": 15.0}},
            steps_override={"bean_steel.restitution": {"levels": 4, "repeats": 1},
                            "bean_steel.static_friction": {"levels": 4, "repeats": 1},
                            "bean_steel.rolling_friction": {"levels": 4, "repeats": 1, "low": 0.04, "high": 0.06}})
    p = result.params
    assert result.ok and all(s.status == "ok" for s in result.steps)
    assert p["bean_steel.restitution"] == pytest.approx(0.5, abs=0.01)
    assert p["bean_steel.static_friction"] == pytest.approx(0.4, abs=0.01)
    assert p["bean_steel.rolling_friction"] == pytest.approx(0.05, rel=0.03)
    assert all(s.relative_error < 0.02 for s in result.steps)


def test_outside_range_is_flagged_not_extrapolated(tmp_path):
    data = {"bean": {"size": {"length_mm": 6.0, "width_mm": 6.0, "thickness_mm": 6.0}, "n_spheres": 1},
            "bench": {"drop": {"drop_height_mm": 100.0, "rebound_mm": 90.0},  # needs e ~ 0.95
                      "slide": {"slide_angle_deg": 24.0}, "roll": {"incline_deg": 30, "release_mm": 50,
                                                                   "roll_distance_mm": 200}}}
    result = calibrate_steel(Experiment(data), Runner(tmp_path, jobs=1, progress=False),
                             only=("bean_steel.restitution",),
                             steps_override={"bean_steel.restitution": {"levels": 3, "repeats": 1}})
    step = result.steps[0].to_dict()
    assert step["status"] == "outside" and step["value"] is None and "try the range" in step["message"]
    assert step["value_used"] == pytest.approx(0.6)  # the closest level, flagged, not an extrapolation


def test_calibrate_cli_rejects_bad_experiment(tmp_path, capsys):
    bad = tmp_path / "exp.toml"
    bad.write_text("[bench.drop]\ndrop_height_mm = 360\n")
    assert main(["calibrate", "steel", str(bad), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert "bench.drop.rebound_mm" in capsys.readouterr().err
    assert main(["calibrate", "steel", str(tmp_path / "none.toml"), "--no-progress"]) == 2


def test_calibrate_with_an_effect_active(tmp_path):
    """With restitution falling with impact speed, the same rebound needs a higher base restitution."""
    sphere = {"bean": {"size": {"length_mm": 6.0, "width_mm": 6.0, "thickness_mm": 6.0}, "n_spheres": 1},
              "bench": {"drop": {"drop_height_mm": 360.0, "rebound_mm": 71.0}, "slide": {"slide_angle_deg": 24.0},
                        "roll": {"incline_deg": 30, "release_mm": 50, "roll_distance_mm": 200}}}
    runner = Runner(tmp_path, jobs=1, progress=False)
    kw = dict(only=("bean_steel.restitution",),
              steps_override={"bean_steel.restitution": {"levels": 4, "repeats": 1}})
    plain = calibrate_steel(Experiment(sphere), runner, **kw).params["bean_steel.restitution"]
    effect = {"effects.velocity_dependent_restitution.k": 0.25, "effects.velocity_dependent_restitution.v_ref_m_s": 1.0}
    result = calibrate_steel(Experiment(sphere), runner, effect_values=effect, **kw).to_dict()
    assert plain == pytest.approx(math.sqrt(71 / 360), abs=0.01)  # a sphere: e = sqrt(H2 / H1)
    # e(v) = e0 (v / 1 m/s)^-0.25 at v = sqrt(2 g 0.36) = 2.66 m/s: e0 = 0.444 x 2.66^0.25 = 0.569.
    assert result["params"]["bean_steel.restitution"] == pytest.approx(0.444 * 2.66 ** 0.25, abs=0.015)
    assert result["params"]["effects.velocity_dependent_restitution.k"] == 0.25


def test_the_runs_a_verification_needs_follow_its_scatter():
    """n = (2 sd / target)^2 for a 95 % half-width (t ~ 2), never fewer than it has, never more than the cap."""
    from calibration.stats.verification import MAX_VERIFICATION_RUNS, runs_for_half_width
    values = [9.0, 11.0] * 5                                   # sd 1.054 (ddof 1)
    assert runs_for_half_width(values, 0.5) == 18              # ceil((2 x 1.054 / 0.5)^2) = 17.8 -> 18
    assert runs_for_half_width(values, 5.0) == 10              # already precise enough: what it has
    assert runs_for_half_width(values, 0.01) == MAX_VERIFICATION_RUNS
    assert runs_for_half_width([4.0], 0.1) == 1                # one run shows no scatter: nothing asked


def test_a_scattering_drop_is_verified_until_its_ci_is_as_narrow_as_the_paper_error(tmp_path):
    """The default 12-sphere bean's drops scatter 20-35 % a run: 10 verification drops leave the mean ~8 % unsure.
    With a target of 10 % of the bench value (looser than the paper's 3.5 %, to keep this test a few seconds) the
    step adds drops until the 95 % CI half-width is within it (or the cap), all from the same seed series."""
    from calibration.data.seeds import steel_seed
    from calibration.data.setups import build_rig
    from calibration.paper.steel_plan import StepDefinition
    from calibration.paper.steel_step import VERIFY_ROUND, verify
    from calibration.stats.rules import summarize
    rig = build_rig("drop", {"drop_height_mm": 360.0})
    d = StepDefinition(param="bean_steel.restitution", rig="drop", observable="rebound_mm", measured=71.0, low=0.3,
                       high=0.6, levels=3, repeats=6, setup={}, paper={"relative_error": 0.10})
    params = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.445, 0.0, 0.0))
    specs, _, values = verify(d, rig, params, Runner(tmp_path, jobs=2, progress=False), None)
    first = summarize(values[:6])
    s = summarize(values)
    assert first.sd / first.mean > 0.1                          # it does scatter
    assert len(values) > 6 and [sp.seed for sp in specs] == [steel_seed(0, 0, VERIFY_ROUND, 0, j)
                                                             for j in range(len(specs))]
    assert (s.ci95[1] - s.ci95[0]) / 2 <= 0.10 * 71.0 * 1.15    # within the target (15 % for the sd's own noise)
