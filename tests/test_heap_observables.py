"""What a heap run gives beside its angle (issue 28): the poured bulk density, the heap's profile and a time
signal of the lift, each checked on constructed geometry with a known answer; the rig's own values on a small
heap of the default 12-sphere bean are checked in test_repose.py."""
import math

import numpy as np
import pytest

from rigs.heap import column_surface_mm, lift_at_share, share_out_of_tube
from rigs.image import particle_angle


def test_column_surface_is_the_mean_top_of_a_flat_charge():
    """A square lattice of 2 mm spheres filling a 36 mm tube to 10 layers: every column's top sphere ends at
    10 x 4 mm = 40 mm, so the surface is 40 mm exactly; one sphere lifted 4 mm above the rest moves the mean by
    4 mm / (squares covered) only."""
    r = 2e-3
    g = np.arange(-16e-3, 16.1e-3, 2 * r)
    x, y = np.meshgrid(g, g)
    keep = np.hypot(x, y) < 16e-3
    cols = np.column_stack([x[keep], y[keep]])
    layers = [np.column_stack([cols, np.full(len(cols), r + k * 2 * r)]) for k in range(10)]
    spheres = np.concatenate(layers)
    radii = np.full(len(spheres), r)
    assert column_surface_mm(spheres, radii, 36.0) == pytest.approx(40.0, abs=1e-9)
    bumped = np.concatenate([spheres, [[0.0, 0.0, 40e-3 + r]]])
    surface = column_surface_mm(bumped, np.append(radii, r), 36.0)
    n_squares = len(np.unique(np.floor(cols * 1e3 / 3.0).astype(int), axis=0))
    assert surface == pytest.approx(40.0 + 4.0 / n_squares, abs=1e-9)
    with pytest.raises(ValueError, match="no bean in the tube"):
        column_surface_mm(spheres + [1.0, 0, 0], radii, 36.0)


def test_share_out_counts_beans_below_the_rim_or_outside_the_wall():
    pos = np.array([[0.0, 0.0, 0.010],    # inside, above a 5 mm rim: in the tube
                    [0.0, 0.0, 0.003],    # below the rim: out
                    [0.03, 0.0, 0.020],   # outside the 18 mm radius: out
                    [0.01, 0.01, 0.030]])  # inside (14 mm from the axis), above: in
    assert share_out_of_tube(pos, 0.005, 0.018) == pytest.approx(0.5)
    assert share_out_of_tube(pos, 0.05, 0.018) == 1.0


def test_lift_at_share_interpolates_between_checks():
    trace = [[0.0, 0.0], [10.0, 0.2], [20.0, 0.6], [30.0, 1.0]]
    assert lift_at_share(trace, 0.5) == pytest.approx(17.5)       # 0.2 -> 0.6 over 10 mm
    assert lift_at_share(trace, 0.9) == pytest.approx(27.5)
    assert lift_at_share(trace, 0.0) == 0.0
    with pytest.raises(ValueError, match="never reached 0.9"):
        lift_at_share(trace[:3], 0.9)


def _two_slope_heap(lower_deg, upper_deg, height_mm=40.0, r_mm=0.2):
    """Small spheres on the surface of a symmetric heap whose flanks are ``lower_deg`` below half its height and
    ``upper_deg`` above (side view: x along the view, z up)."""
    h2 = height_mm / 2
    run_low, run_up = h2 / math.tan(math.radians(lower_deg)), h2 / math.tan(math.radians(upper_deg))
    half = run_low + run_up
    x = np.linspace(-half, half, 4001)
    d = half - np.abs(x)                      # horizontal distance from the toe
    z = np.where(d <= run_low, d * math.tan(math.radians(lower_deg)),
                 h2 + (d - run_low) * math.tan(math.radians(upper_deg)))
    spheres = np.column_stack([x, np.zeros_like(x), z - r_mm]) * 1e-3
    return spheres, np.full(len(x), r_mm * 1e-3)


@pytest.mark.parametrize("lower, upper", [(20.0, 35.0), (32.0, 18.0), (28.0, 28.0)])
def test_profile_halves_recover_a_two_slope_heap(lower, upper):
    """The envelope's bins sample the surface every 1.5 mm; a line through the bins of each half recovers its
    slope to within 1 deg (the bins straddling the kink at half height bend the fit a little)."""
    spheres, radii = _two_slope_heap(lower, upper)
    out = particle_angle(spheres, radii)
    assert out["lower_deg"] == pytest.approx(lower, abs=1.0)
    assert out["upper_deg"] == pytest.approx(upper, abs=1.0)
    assert min(lower, upper) - 1.0 <= out["repose_deg"] <= max(lower, upper) + 1.0


def test_the_virtual_lab_has_bench_noise_for_everything_a_bench_reads():
    """fake-lab adds noise to every measured observable of every rig; one without a noise level would be a
    KeyError in the middle of a lab (the heap's new readings and the silo's were added together with theirs)."""
    from calibration.data.measurements import MEASURED_OBSERVABLES
    from calibration.diagnosis.fakelab import DEFAULT_NOISE
    measured = {obs for names in MEASURED_OBSERVABLES.values() for obs in names}
    assert measured <= set(DEFAULT_NOISE), sorted(measured - set(DEFAULT_NOISE))
