"""The tilting-plate rig."""
import math

import numpy as np
import pytest

from beans import ContactPair, ContactParams
from rigs import SlideRig, check_rig


def _params(mu):
    return ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.445, mu, 0.0))


@pytest.mark.parametrize("mu", [0.3, 0.6])
def test_flat_block_slides_at_atan_mu(mu):
    # Coulomb: a block on a slowly tilting plate breaks away at tan(alpha) = mu. 0.5 deg is the issue's
    # tolerance; measured 0.03 deg (the onset detector lags by ~0.1 deg at 1 deg/s; the rest is the solver).
    # The tilt starts from horizontal as on the bench: a box placed on an already tilted plate broke away
    # up to 1.2 deg late (Bullet's box-box manifold); the sphere-contact bean slider does not (next test).
    obs = SlideRig(slider="block").run(_params(mu), seed=0)
    assert obs.ok, obs.reason
    assert obs.values["slide_angle_deg"] == pytest.approx(math.degrees(math.atan(mu)), abs=0.5)


def test_glued_beans_slide_at_atan_mu():
    # Six glued beans touch with 12 spheres; a rigid multi-contact body still breaks away at atan(mu)
    # (measured within 0.05 deg), even though it creeps ~0.03 mm per degree before (why the onset is a speed).
    # Started at 0, 10, 15, 20 and 22 deg it broke away at 24.29-24.33 deg (atan 0.452 = 24.32).
    for start in (0.0, 20.0):
        obs = SlideRig(start_angle_deg=start).run(_params(0.452), seed=0)
        assert obs.ok, obs.reason
        assert obs.values["slide_angle_deg"] == pytest.approx(math.degrees(math.atan(0.452)), abs=0.5)


def test_a_start_above_the_onset_starts_again_lower_and_reads_the_same():
    # Placed at 30 deg, above atan(0.452) = 24.32, the glued beans slide while they settle: a reading then would be
    # the start angle. The rig starts again 5 deg lower (25: still above, again) and at 20 reads the onset from
    # below; the glued beans break away within 0.05 deg of the same angle from any start below it (above), so
    # the same 0.5 deg tolerance as the test before.
    obs = SlideRig(start_angle_deg=30.0).run(_params(0.452), seed=0)
    assert obs.ok, obs.reason
    assert obs.metadata["restarted_from_deg"] == [30.0, 25.0]
    assert obs.values["slide_angle_deg"] == pytest.approx(math.degrees(math.atan(0.452)), abs=0.5)


def test_a_model_run_starts_near_the_coulomb_onset_and_reads_as_from_the_bench_start():
    # What diagnose's runs of a slide take (Rig.sped_up_for): the tilt starts COULOMB_START_MARGIN_DEG below
    # atan(mu_s), here 21.3 deg instead of 5, and the angle is the bench start's within 0.1 deg (starts 0-22 deg
    # read 24.29-24.33); the simulated tilt is what it saves.
    from rigs.slide import COULOMB_START_MARGIN_DEG
    bench = SlideRig(start_angle_deg=5.0, tilt_rate_deg_s=2.0)
    fast = bench.sped_up_for(_params(0.452))
    assert fast.start_angle_deg == pytest.approx(round(math.degrees(math.atan(0.452)) - COULOMB_START_MARGIN_DEG, 1))
    a, b = bench.run(_params(0.452), seed=0), fast.run(_params(0.452), seed=0)
    assert a.ok and b.ok and "restarted_from_deg" not in b.metadata
    assert b.values["slide_angle_deg"] == pytest.approx(a.values["slide_angle_deg"], abs=0.1)
    assert b.metadata["simulated_s"] < 0.4 * a.metadata["simulated_s"]
    # A block or a sled on a bed does not break away at the same angle from any start: they keep theirs.
    assert SlideRig(slider="block").sped_up_for(_params(0.452)).start_angle_deg == 0.0


def test_slide_rig_contract():
    check_rig(SlideRig(start_angle_deg=20.0, n_beans=2), _params(0.452), seeds=(0,))


def test_no_slide_is_a_failed_run():
    obs = SlideRig(slider="block", start_angle_deg=20.0, max_angle_deg=25.0).run(_params(0.6), seed=0)
    assert obs.status == "failed" and "no slide" in obs.reason


def test_too_many_beans_for_the_compound_limit():
    rig = SlideRig(n_beans=12)
    obs = None
    with pytest.raises(ValueError, match="16-child"):
        obs = rig.run(_params(0.452), seed=0)
    assert obs is None
    with pytest.raises(ValueError, match="slider"):
        SlideRig(slider="puck")


@pytest.mark.slow  # 12-sphere sleds on a bean bed (~40 s)
def test_a_sled_on_a_bean_bed_follows_bean_bean_friction_not_the_plates():
    """A sled of 4 glued beans on a bed of glued beans (default 12-sphere clumps; a 40 mm bed and 10 deg/s to
    keep it short), seeds 0-3 (each a different bed and seat). A sled at rest has settled into a seat, a
    local minimum of its height, so it must be lifted or pushed up a facet to move: no onset below the friction
    angle atan(mu) (0.5 deg allowed for the onset's speed threshold). The interlocking of the bumps adds a
    lot (mean 34 deg at mu 0.2, seeds spread 12-46 deg; docs/bean-bean-information.md): a bed test measures friction and
    geometry together, which is why it is simulated, not inverted with tan. Raising mu 0.2 -> 0.7 must raise
    the mean by more than 5 deg, and the steel plate under the bed must not matter (never touched)."""
    from rigs import BedSlideRig
    rig = BedSlideRig(bed_size_mm=40.0, tilt_rate_deg_s=10.0, n_beans=4, sled_layout="grid", sled_axis="across",
                      confirm_mm=1.0, max_angle_deg=60.0)

    def angles(mu_bb, mu_bs):
        runs = [rig.run(ContactParams(ContactPair(0.39, mu_bb, 0.05), ContactPair(0.445, mu_bs, 0.09)), seed=s)
                for s in range(4)]
        assert all(r.ok for r in runs), [r.reason for r in runs]
        return np.array([r.values["slide_angle_deg"] for r in runs])

    low = angles(0.2, 0.45)
    assert np.all(low >= math.degrees(math.atan(0.2)) - 0.5)
    assert angles(0.7, 0.45).mean() > low.mean() + 5.0
    assert np.array_equal(angles(0.2, 0.6), low)


def test_bed_slide_setup_names_the_field():
    from rigs import BedSlideRig
    with pytest.raises(ValueError, match=r"bed_slide.slider = 'block'"):
        BedSlideRig(slider="block")
    with pytest.raises(ValueError, match="bed_size_mm"):
        BedSlideRig(bed_size_mm=500.0)


def test_the_default_sled_follows_static_friction_and_never_starts_below_its_angle():
    """The bed_slide default (issue 44): three beans end to end along the slope on a 60 mm bed, 10 deg/s, the slide
    confirmed over 5 mm; default 12-sphere beans. Measured over 8 seeds at each end of the ascent box's static
    friction (bench/bench_bean_bean_tests.py): +14 deg from 0.3 to 0.6, onset sd 2.9 deg. Here 3 seeds an end: the
    difference of means has an se of ~2.4 deg, so it must exceed 7 deg (half the measured response, ~3 se under
    it). As for every sled at rest in a seat, no onset below the friction angle (0.5 deg for the speed threshold)."""
    from rigs import BedSlideRig
    rig = BedSlideRig()

    def angles(mu_bb):
        runs = [rig.run(ContactParams(ContactPair(0.43, mu_bb, 0.095), ContactPair(0.445, 0.452, 0.091)), seed=s)
                for s in range(3)]
        assert all(r.ok for r in runs), [r.reason for r in runs]
        return np.array([r.values["slide_angle_deg"] for r in runs])

    low, high = angles(0.3), angles(0.6)
    assert np.all(low >= math.degrees(math.atan(0.3)) - 0.5)
    assert np.all(high >= math.degrees(math.atan(0.6)) - 0.5)
    assert high.mean() - low.mean() > 7.0


def test_sled_layouts_name_the_field_and_size_the_bed():
    from rigs import BedSlideRig
    for key, value in (("sled_layout", "pile"), ("sled_axis", "up"), ("bed_pattern", "glued")):
        with pytest.raises(ValueError, match=f"bed_slide.{key} = '{value}'"):
            BedSlideRig(**{key: value})
    # Three end to end along the slope: 3 x (9.76 + 3) mm and one bed bean (9.76 + 1 mm) of offset.
    assert BedSlideRig().sled_span_mm() == pytest.approx(3 * 12.76 + 10.76)
    assert BedSlideRig(sled_layout="abreast", sled_axis="along").sled_span_mm() == pytest.approx(3 * 9.07 + 7.07)
