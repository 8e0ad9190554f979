"""The cylinder-lift repose rig on a small heap (150 beans; full scale lives in bench/bench_repose.py).

150 beans in the paper's 36 mm tube make a heap ~24 mm high, three to four beans deep: small, but the tube stays
wide in bean lengths (3.7) so the charge flows out rather than riding up as a plug. 80 beans (two layers) are
too few to have flanks: on seeds 0-2 their image and particle angles differed by 4.3, 1.6 and 9.4 deg.
"""
import math

import numpy as np
import pytest

from beans import ContactPair, ContactParams
from rigs import ReposeRig, check_rig
from rigs.camera import camera_side_view, side_silhouette, view_coordinates
from rigs.image import particle_angle
from rigs.packing import rotation_matrix
from rigs.image import measure_repose_angle

PAPER_BB = ContactPair(0.39, 0.53, 0.092)
STEEL = ContactPair(0.4826, 0.449, 0.0715)  # our steel calibration (docs/heap-model.md)
# How far the image angle and the particle-envelope angle of one 150-bean heap may differ. Their difference
# scatters from heap to heap (seeds 0-6, 2026-12-18: +2.0, +1.1, -0.5, -1.2, +1.0, +0.6, +0.8 deg; sd 1.1), and
# which heap a seed draws differs between machines (seed 0 read +2.0 here, inside 2 on the machine before), so 3
# deg is ~2.5 sd: a real disagreement, such as the lone runaway bean that once flattened the particle fit by
# 6.6 deg (docs/heap-model.md), still fails.
IMAGE_PARTICLE_DEG = 3.0


@pytest.fixture(scope="module")
def small_heap():
    rig = ReposeRig(n_seeds=150)
    params = ContactParams(PAPER_BB, STEEL)
    return rig, params, check_rig(rig, params, seeds=(0,))[0]


@pytest.mark.slow  # a 150-bean heap (~45 s)
def test_small_heap_contract_and_plausible_shape(small_heap):
    rig, params, obs = small_heap
    v = obs.values
    # A heap, not a spill: flanks between 10 and 45 deg, nobody left the floor, heap lower than the column.
    assert 10.0 < v["repose_deg"] < 45.0
    assert v["beans_off_floor"] == 0
    assert 5.0 < v["heap_height_mm"] < 60.0
    # The heap is wider than the tube it came from (the beans flowed out).
    assert v["heap_radius_mm"] > rig.cylinder_diameter_mm / 2
    phases = obs.metadata["phases"]
    assert set(phases) == {"generate", "fill", "lift", "settle", "measure"}
    # The lift ends when the rim clears the heap: above the heap height, below the 4-diameter limit.
    rim_mm = phases["lift"]["simulated_s"] * rig.lift_speed_mm_s
    assert v["heap_height_mm"] < rim_mm < 4 * rig.cylinder_diameter_mm


@pytest.mark.slow  # the 150-bean heap above
def test_small_heap_bulk_density_profile_and_lift_signal(small_heap):
    """The observables a heap gives beside its angle, on the default 12-sphere bean. Poured bulk density as a
    solid fraction (bulk / the bean's density): random loose packings of frictional grains this elongated sit
    near 0.55-0.6, random close ~0.7, and a tube 5 equivalent diameters wide loosens the charge near its wall, so
    0.45-0.70. The lift signal: the share of beans out of the tube rises from 0 to 1 with the lift, half are out
    before 90 % are, and both before the rim cleared the heap."""
    rig, _, obs = small_heap
    v, meta = obs.values, obs.metadata
    solid_fraction = v["bulk_density_kg_m3"] / rig.bean.density_kg_m3
    assert 0.45 < solid_fraction < 0.70, solid_fraction
    # The charge's surface (the bulk density's volume) lies below the fill's highest bean top.
    assert 0 < meta["column_surface_mm"] <= meta["fill_column_mm"]
    trace = np.array(meta["lift_trace"])
    assert trace[0, 1] == 0.0 and trace[-1, 1] == 1.0
    rim_mm = obs.metadata["phases"]["lift"]["simulated_s"] * rig.lift_speed_mm_s
    assert 0 < v["lift_half_out_mm"] < v["lift_90_out_mm"] <= rim_mm + 1e-9
    for k in ("repose_lower_deg", "repose_upper_deg"):
        assert 5.0 < v[k] < 50.0, (k, v[k])


@pytest.mark.slow  # a 150-bean heap (~45 s)
def test_image_and_particle_angles_agree_within_three_degrees(small_heap):
    """Two readings of one heap's flanks, the photos' and the bean centres' envelope (IMAGE_PARTICLE_DEG)."""
    _, _, obs = small_heap
    assert abs(obs.values["repose_deg"] - obs.values["repose_particles_deg"]) < IMAGE_PARTICLE_DEG


@pytest.mark.parametrize("method", ["random", "deposit"])
def test_fill_is_non_overlapping_and_inside_the_tube(method):
    from beans import build_bean_model
    rig = ReposeRig(n_seeds=150, fill_method=method)
    model = build_bean_model(rig.bean)
    fills = rig.fill_positions(model, np.random.default_rng(3))
    assert len(fills) == 150
    spheres = np.concatenate([p + model.centres_m @ rotation_matrix(q).T for p, q in fills])
    radii = np.tile(model.radii_m, len(fills))
    owner = np.repeat(np.arange(len(fills)), len(model.radii_m))
    inner = rig.cylinder_diameter_mm * 5e-4
    assert np.all(np.hypot(spheres[:, 0], spheres[:, 1]) + radii <= inner + 1e-9)
    assert np.all(spheres[:, 2] - radii >= 0)
    from scipy.spatial import cKDTree
    pairs = cKDTree(spheres).query_pairs(2 * radii.max())
    for i, j in pairs:
        if owner[i] != owner[j]:
            assert np.linalg.norm(spheres[i] - spheres[j]) >= radii[i] + radii[j]
    # Same seed, same fill.
    again = rig.fill_positions(model, np.random.default_rng(3))
    assert all(np.array_equal(a[0], b[0]) and a[1] == b[1] for a, b in zip(fills, again))
    if method == "deposit":
        # Each bean was lowered to its first contact: its closest approach to the floor or to a bean poured
        # before it is the deposit's clearance (0.1 mm), to rounding.
        from rigs.packing import DEPOSIT_GAP_M
        per_bean = len(model.radii_m)
        for k in range(1, len(fills)):
            mine = slice(k * per_bean, (k + 1) * per_bean)
            below = slice(0, k * per_bean)
            gaps = np.linalg.norm(spheres[mine][:, None, :] - spheres[below][None, :, :], axis=2) \
                - radii[mine][:, None] - radii[below][None, :]
            floor_gap = float(np.min(spheres[mine][:, 2] - radii[mine]))
            assert min(float(gaps.min()), floor_gap) == pytest.approx(DEPOSIT_GAP_M, abs=1e-9)


def test_a_deposited_column_stands_lower_than_a_random_one():
    """Beans lowered into the hollows pack denser than beans placed at random in the air: 1000 beans stand
    474 mm against 593 (seed 0, docs/heap-model.md); 150 must stand lower too."""
    from beans import build_bean_model
    tops = {}
    for method in ("random", "deposit"):
        rig = ReposeRig(n_seeds=150, fill_method=method)
        model = build_bean_model(rig.bean)
        tops[method] = max(float(p[2]) for p, _ in rig.fill_positions(model, np.random.default_rng(0)))
    assert tops["deposit"] < 0.9 * tops["random"]


def test_shape_rule_needs_a_tenth_of_a_second_of_a_steady_heap():
    from rigs.heap import shape_holds as _shape_holds
    steady = [[0.05, 30.0, 40.0, 9.0], [0.10, 30.05, 40.1, 5.0], [0.15, 29.98, 40.05, 3.0]]
    assert _shape_holds(steady, 2)
    assert not _shape_holds(steady[:2], 2)                           # only 0.05 s seen
    assert not _shape_holds([*steady[:2], [0.15, 30.3, 40.05, 3.0]], 2)  # the angle still moves 0.3 deg
    assert not _shape_holds([*steady[:2], [0.15, 30.0, 39.6, 3.0]], 2)   # the heap still sinks 0.5 mm
    assert not _shape_holds([[0.05, None, None, 9.0], *steady[1:]], 2)   # no heap yet at the start


@pytest.mark.slow  # a 150-bean heap (~25 s)
def test_calm_fill_and_shape_settle_end_early_on_a_valid_heap():
    """The quick protocol: deposited column, fill until it stops falling, settle until the shape holds. The
    fill must end before its 0.6 s limit but not before the column could have fallen into place (the
    deposited column's top sinks ~25 % of its height; a free fall of even 5 mm takes 0.03 s), and the
    settle must have ended by one of its two rules."""
    rig = ReposeRig(n_seeds=150, fill_method="deposit", fill_until="calm", settle_until="shape")
    obs = rig.run(ContactParams(PAPER_BB, STEEL), seed=0)
    assert obs.ok, obs.reason
    phases = obs.metadata["phases"]
    assert 0.03 < phases["fill"]["simulated_s"] < rig.fill_s
    trace = obs.metadata["settle_trace"]
    assert trace and trace[-1][0] <= phases["settle"]["simulated_s"] + 1e-9
    by_shape = len(trace) >= 3 and trace[-1][0] == pytest.approx(phases["settle"]["simulated_s"]) and \
        max(r[1] for r in trace[-3:]) - min(r[1] for r in trace[-3:]) <= 0.1
    by_speed = trace[-1][3] < rig.settle_speed_mm_s * 5  # the speed rule fired within the last 0.05 s
    assert by_shape or by_speed
    assert 10.0 < obs.values["repose_deg"] < 45.0
    assert abs(obs.values["repose_deg"] - obs.values["repose_particles_deg"]) < IMAGE_PARTICLE_DEG


def test_silhouette_and_particle_fit_on_a_known_cone():
    """Spheres packed on a cone surface of 30 deg: both measuring methods must return 30 deg within 1 deg
    (the spheres' own radius rounds the profile; 1 deg is the size of that bias on a 2 mm sphere carpet)."""
    rng = np.random.default_rng(0)
    r = 0.001
    pts = []
    for _ in range(6000):
        rho = 0.05 * math.sqrt(rng.random())
        a = rng.random() * 2 * math.pi
        z = max(0.0, (0.05 - rho) * math.tan(math.radians(30)))
        pts.append([rho * math.cos(a), rho * math.sin(a), z * rng.random()])
        pts.append([rho * math.cos(a), rho * math.sin(a), z])
    pts = np.array(pts)
    radii = np.full(len(pts), r)
    img = side_silhouette(pts, radii, 6.0)
    assert abs(measure_repose_angle(img)["repose_deg"] - 30.0) < 1.0
    assert abs(particle_angle(pts, radii)["repose_deg"] - 30.0) < 1.0
    # A bean that rolled away and lies apart (beyond the toe, 5 mm up on another bean) is not part of the heap
    # for either method.
    runaway = np.vstack([pts, [[-0.09, 0.0, 0.0], [-0.09, 0.0, 0.005]]])
    rr = np.full(len(runaway), r)
    assert abs(particle_angle(runaway, rr)["repose_deg"] - 30.0) < 1.0
    assert abs(measure_repose_angle(side_silhouette(runaway, rr, 6.0))["repose_deg"] - 30.0) < 1.0
    # The same cone in a PyBullet world, photographed by TinyRenderer (the default camera).
    from rigs.world import World
    with World() as world:
        c = world.client
        floor = c.createMultiBody(0, c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.25, 0.25, 0.005]),
                                  basePosition=[0, 0, -0.005])
        surface = pts[1::2][::3]                     # the cone's surface points only, fewer bodies
        shape = c.createCollisionShape(c.GEOM_SPHERE, radius=r)
        bodies = [c.createMultiBody(0, shape, basePosition=p.tolist()) for p in surface]
        photo = camera_side_view(c, bodies, floor, surface, np.full(len(surface), r), 6.0)
    assert photo.ndim == 3 and photo[0, 0].max() < 60       # a dark backdrop, beans bright
    assert abs(measure_repose_angle(photo)["repose_deg"] - 30.0) < 1.0


def test_views_from_several_azimuths_see_an_uneven_heap_as_it_is():
    """An elliptic cone (semi-axes a = 50 mm along x, b = 35 mm along y, height H = a tan 25 deg): seen from
    azimuth phi its outline is a triangle of slope H / sqrt(a^2 cos^2 phi + b^2 sin^2 phi) (the support function
    of its elliptic cross-sections), 25 deg at 0, 33.7 deg at 90. Each view's silhouette and particle angle must
    hit that within 1 deg (the sphere-carpet bias above), and PyBullet's camera turned to 90 deg must see the
    steep sides (the camera turns with the azimuth; at 0 it would see 25 deg)."""
    rng = np.random.default_rng(1)
    a, b, r = 0.05, 0.035, 0.001
    height = a * math.tan(math.radians(25))
    rho = np.sqrt(rng.random(8000))
    t = rng.random(8000) * 2 * math.pi
    surface = np.column_stack([a * rho * np.cos(t), b * rho * np.sin(t), height * (1 - rho)])
    radii = np.full(len(surface), r)
    for azimuth in (0.0, 45.0, 90.0, 135.0):
        phi = math.radians(azimuth)
        expected = math.degrees(math.atan(height / math.hypot(a * math.cos(phi), b * math.sin(phi))))
        view = view_coordinates(surface, azimuth)
        assert abs(particle_angle(view, radii)["repose_deg"] - expected) < 1.0, azimuth
        assert abs(measure_repose_angle(side_silhouette(view, radii, 6.0))["repose_deg"] - expected) < 1.0, azimuth
    from rigs.world import World
    few = surface[::4]
    with World() as world:
        c = world.client
        floor = c.createMultiBody(0, c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.25, 0.25, 0.005]),
                                  basePosition=[0, 0, -0.005])
        shape = c.createCollisionShape(c.GEOM_SPHERE, radius=r)
        bodies = [c.createMultiBody(0, shape, basePosition=p.tolist()) for p in few]
        side = camera_side_view(c, bodies, floor, few, np.full(len(few), r), 6.0, azimuth_deg=90.0)
    assert abs(measure_repose_angle(side)["repose_deg"] - math.degrees(math.atan(height / b))) < 1.0


def test_a_blow_up_is_a_failed_run_with_its_reason(tmp_path):
    """A user effect pushing beans upward far harder than gravity throws them out of the world: the run must
    fail and say so, not return an angle."""
    from beans.effects import REGISTRY
    module = tmp_path / "rocket.py"
    module.write_text(
        "from beans.effects import Effect, EffectParameter\n"
        "class Rocket(Effect):\n"
        "    name = 'test_rocket'\n"
        "    summary = explanation = reference = 'test only'\n"
        "    parameters = {'g_multiple': EffectParameter('1', 0.0, 1000.0, 0.0, 'upward force / weight')}\n"
        "    strength = 'g_multiple'\n"
        "    adds_energy = True\n"
        "    def before_step(self, world):\n"
        "        c = world.client\n"
        "        for b in world.beans:\n"
        "            p = c.getBasePositionAndOrientation(b.body)[0]\n"
        "            c.applyExternalForce(b.body, -1, [0, 0, self.values['g_multiple'] * b.mass_kg * 9.81], p, c.WORLD_FRAME)\n")
    REGISTRY.load_module(module)
    rig = ReposeRig(n_seeds=20, fill_s=0.0, lift_speed_mm_s=200.0)
    params = ContactParams(PAPER_BB, STEEL).with_values({"effects.test_rocket.g_multiple": 500.0})
    obs = rig.run(params, seed=0)
    assert not obs.ok and obs.values == {}
    assert "left the world" in obs.reason


def test_a_heap_still_flowing_is_a_failed_run():
    rig = ReposeRig(n_seeds=30, fill_s=0.0, lift_speed_mm_s=200.0, max_settle_s=0.1, settle_speed_mm_s=0.01)
    obs = rig.run(ContactParams(PAPER_BB, STEEL), seed=0)
    assert not obs.ok and "during the settle: the heap was still moving" in obs.reason


def test_bad_setup_names_the_field():
    with pytest.raises(ValueError, match="n_seeds"):
        ReposeRig(n_seeds=3)
    with pytest.raises(ValueError, match="lift_speed_mm_s"):
        ReposeRig(lift_speed_mm_s=-1.0)
    with pytest.raises(ValueError, match=r"image_views = 0: must be an integer in \[1, 36\]"):
        ReposeRig(image_views=0)
    with pytest.raises(ValueError, match=r"repose.fill_method = 'pour': must be 'random' or 'deposit'"):
        ReposeRig(fill_method="pour")
    with pytest.raises(ValueError, match=r"repose.settle_until = 'time'"):
        ReposeRig(settle_until="time")
