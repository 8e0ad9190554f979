"""Clear failures instead of hangs: a bean that cannot fit the tube, a heap too low to have flanks; a large bean
checked on a grid scaled to its size."""

import numpy as np
import pytest

from beans import BeanSpec, ContactPair, ContactParams, build_bean_model
from rigs import SimulationFailure

SPHERE = BeanSpec(length_mm=6.0, width_mm=6.0, thickness_mm=6.0, n_spheres=1)
PARAMS = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.5, 0.0, 0.0))


def test_a_bean_that_cannot_fit_the_tube_fails_the_run_instead_of_hanging():
    from rigs.packing import fill_cylinder
    big = build_bean_model(BeanSpec(length_mm=16.0, width_mm=16.0, thickness_mm=16.0, n_spheres=1))
    with pytest.raises(SimulationFailure, match="the packing failed: no bean could be placed inside the 15 mm tube"):
        fill_cylinder(big, np.random.default_rng(0), 10, 15.0)

def test_a_heap_too_low_to_have_flanks_is_a_failed_run():
    """Issue 16 item 4: 30 beans through a 15 mm tube spread into a layer ~9 mm high (1.6 bean thicknesses, seeds
    0 and 1 when this was written) that used to report 'ok' at 3-5 deg. With the default lowest heap of two bean
    thicknesses (10.8 mm for the default bean) it is a failed run with the heights in its reason; the same heap
    with the limit lowered to one thickness gives its (meaningless) number, so the reason is the height check."""
    from rigs import ReposeRig
    params = ContactParams(bean_bean=ContactPair(0.5, 0.5, 0.05), bean_steel=ContactPair(0.45, 0.45, 0.09))
    setup = dict(n_seeds=30, cylinder_diameter_mm=15.0, fill_s=0.1, lift_speed_mm_s=60.0, renderer="silhouette",
                 image_views=1)
    low = ReposeRig(**setup).run(params, seed=0)
    assert not low.ok and low.values == {}
    assert "too low to have flanks" in low.reason and "less than 2 bean thicknesses (10.8 mm)" in low.reason
    assert ReposeRig(**setup, min_heap_height_beans=1.0).run(params, seed=0).values["heap_height_mm"] < 10.8

def test_a_large_bean_is_checked_on_a_grid_scaled_to_its_size():
    """A 40 x 20 x 20 mm bean (took > 20 s at a fixed 0.05 mm grid): 200 cells along its length, so its volume
    check is as accurate, relative to its size, as a 10 mm bean's at 0.05 mm (the midpoint rule's error goes
    as (spacing / size)^2: ~0.1 %; the fit itself matches volume to ~0.2 %, hence 1 %)."""
    from beans.clump import union_mass_properties
    model = build_bean_model(BeanSpec(length_mm=40.0, width_mm=20.0, thickness_mm=20.0))
    assert abs(model.fit.quality()["volume_error_pct"]) < 1.0
    # One sphere of radius 10 mm: 4/3 pi r^3 = 4188.8 mm^3 at the size-scaled spacing (0.1 mm).
    volume, _, _ = union_mass_properties(np.zeros((1, 3)), np.array([10.0]))
    assert volume == pytest.approx(4 / 3 * np.pi * 1000, rel=0.002)
