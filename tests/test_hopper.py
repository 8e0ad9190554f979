"""The silo-discharge rig (rigs/hopper.py): its orifice's geometry and Beverloo's law by hand, then a small
discharge of the default 12-sphere bean against Beverloo's law. Full scale and the rig's scatter and response
across the bean-bean box: bench/bench_heap_information.py."""
import math

import pytest

from rigs import HopperRig, RIGS
from rigs.hopper import beverloo_flow_g_s
from tests.helpers import SILO_PARAMS as PAPER


def test_the_24_gon_orifice_has_the_area_of_a_circle_0_29_percent_wider():
    """24 plate segments whose inner faces stand D/2 from the axis leave a regular 24-gon of inradius D/2: area
    24 (D/2)^2 tan(pi/24), i.e. 1.0029 D as an equal-area circle."""
    rig = HopperRig(orifice_diameter_mm=36.0)
    area = 24 * 18.0 ** 2 * math.tan(math.pi / 24)
    assert math.pi * (rig.orifice_equivalent_diameter_mm / 2) ** 2 == pytest.approx(area, rel=1e-12)
    assert rig.orifice_equivalent_diameter_mm / 36.0 == pytest.approx(1.0029, abs=1e-4)


def test_beverloo_by_hand():
    # 0.58 x 780 kg/m^3 x sqrt(9.81) x (0.036 - 1.5 x 0.00683 m)^2.5, in g/s.
    by_hand = 0.58 * 780 * math.sqrt(9.81) * (0.036 - 1.5 * 0.00683) ** 2.5 * 1e3
    assert beverloo_flow_g_s(780, 36.0, 6.83) == pytest.approx(by_hand, rel=1e-12)
    assert beverloo_flow_g_s(780, 36.0, 6.83, k=3.0) < beverloo_flow_g_s(780, 36.0, 6.83, k=1.5)
    assert beverloo_flow_g_s(780, 8.0, 6.83) == 0.0       # an orifice narrower than k d passes nothing


@pytest.mark.parametrize("key, value, allowed", [
    ("orifice_diameter_mm", 80.0, r"\[5.0, 72.0\]"), ("n_seeds", 20, r"\[50, 5000\]"),
    ("steady_to", 0.2, r"\[0.25, 1.0\]"), ("fill_candidates", 0, r"\[1, 256\]")])
def test_bad_setups_are_refused_with_the_field_and_the_range(key, value, allowed):
    with pytest.raises(ValueError, match=rf"hopper\.{key} = .*{allowed}"):
        HopperRig(**{key: value})


def test_the_rig_is_registered_with_help_for_every_observable():
    assert RIGS["hopper"] is HopperRig and HopperRig.bean_bean_contacts
    assert set(HopperRig.observable_help) == set(HopperRig.observables)


@pytest.fixture(scope="module")
def small_discharge():
    rig = HopperRig(n_seeds=700, silo_diameter_mm=80.0)
    return rig, rig.run(PAPER, seed=0)


@pytest.mark.slow  # a 700-bean discharge (~1.5 min)
def test_a_small_discharge_follows_beverloo(small_discharge):
    """700 beans, 80 mm silo (a charge ~40 mm deep), 36 mm orifice (5.3 bean diameters), the paper's bean-bean
    values. Beverloo's law with C 0.58 and k between 1.5 and 3 (coarse grains; Nedderman 1992) spans 43-153 g/s at
    this bulk density; the simulated flow must lie in that band, with the rig's own bulk density and the equal-area
    orifice. The band is wide because k is: a single simulated rate cannot pin k, and a test of the law's 2.5
    power would need several orifices (bench/)."""
    rig, obs = small_discharge
    assert obs.ok, obs.reason
    v = obs.values
    d = rig.bean.dimensions.equivalent_diameter_mm
    low = beverloo_flow_g_s(v["bulk_density_kg_m3"], rig.orifice_equivalent_diameter_mm, d, k=3.0)
    high = beverloo_flow_g_s(v["bulk_density_kg_m3"], rig.orifice_equivalent_diameter_mm, d, k=1.5)
    assert low < v["flow_rate_g_s"] < high, (low, v["flow_rate_g_s"], high)


@pytest.mark.slow  # the discharge above
def test_the_discharge_curve_is_what_the_observables_say(small_discharge):
    """The scale's readings: one passage a bean, in time order, the last at discharge_time_s; beans retained is
    what did not run out; the flow rate is the slope of the middle 60 % of the curve (recomputed here)."""
    import numpy as np
    rig, obs = small_discharge
    curve = np.array(obs.metadata["discharge_curve"])
    t, n = curve[:, 0], curve[:, 1]
    assert np.all(np.diff(t) >= 0) and list(n) == list(range(1, len(n) + 1))
    assert obs.values["discharge_time_s"] == pytest.approx(t[-1])
    assert obs.values["beans_retained"] == rig.n_seeds - len(n)
    steady = (n >= 0.2 * len(n)) & (n <= 0.8 * len(n))
    from beans import build_bean_model
    mass_g = build_bean_model(rig.bean).mass_kg * 1e3
    assert obs.values["flow_rate_g_s"] == pytest.approx(np.polyfit(t[steady], n[steady], 1)[0] * mass_g)
    solid = obs.values["bulk_density_kg_m3"] / rig.bean.density_kg_m3
    assert 0.45 < solid < 0.70, solid    # as the repose rig's fill (test_repose.py says why)


def _measurement_set(rig: str, setups: list[tuple], observable: str, values=(1.0, 1.1, 0.9)):
    import numpy as np

    from calibration import Condition, MeasurementSet
    return MeasurementSet({(Condition(rig, setup), observable): np.array(values) for setup in setups}, "in memory")


def test_diagnose_plans_a_silo_set_on_bean_bean_rolling_friction():
    """The silo's data recalibrate bean-bean rolling friction (its flow rate's largest response across the box)
    in the window every rolling friction gets (from 0.4x the start) cut at what PyBullet can represent, each
    orifice a condition to hold out."""
    from calibration.diagnosis.plan import make_plan
    setups = [(("n_seeds", 200), ("orifice_diameter_mm", d), ("silo_diameter_mm", 60.0)) for d in (32.0, 36.0, 42.0)]
    plan = make_plan(_measurement_set("hopper", setups, "flow_rate_g_s", (80.0, 84.0, 78.0)), PAPER)
    assert plan.base_keys == ["bean_bean.rolling_friction"] and plan.heldout_rigs == ["hopper"]
    lo, hi = plan.base_bounds["bean_bean.rolling_friction"]
    # 0.4x the start; the top is not 2.5x (0.23) but the most PyBullet's per-body rolling friction can give with
    # the paper's bean-steel values: r_s = (rho_bs - r_b f_s) / f_b >= 0 makes it 2 mu_s,bb mu_r,bs / mu_s,bs.
    assert lo == pytest.approx(0.4 * 0.092) and hi == pytest.approx(2 * 0.53 * 0.0715 / 0.449, rel=1e-9)
    from beans.coefficients import UnrepresentableContact, solve_body_coefficients
    solve_body_coefficients(PAPER.with_values({"bean_bean.rolling_friction": hi}), 2.86e-3)
    with pytest.raises(UnrepresentableContact):
        solve_body_coefficients(PAPER.with_values({"bean_bean.rolling_friction": hi * 1.001}), 2.86e-3)


def test_diagnose_refuses_a_heap_set_and_says_why_and_what_to_use():
    from calibration.diagnosis.plan import make_plan
    from calibration.errors import InputError
    setups = [(("n_seeds", n),) for n in (150, 200, 250)]
    with pytest.raises(InputError, match=r"got repose \(repose: a heap gives one angle .*--method waves"):
        make_plan(_measurement_set("repose", setups, "repose_deg", (30.0, 31.0, 29.0)), PAPER)
