"""Bean geometry and the sphere-clump fit."""
import math

import numpy as np
import pytest
import trimesh

from beans import BeanDimensions, BeanSpec, build_bean_model, ellipsoid_mesh, fit_clump, load_mesh, union_mass_properties


def test_equivalent_diameter_and_sphericity_match_paper():
    d = BeanDimensions(9.76, 6.07, 5.39)
    # Paper eqs. (1), (2): 6.83 mm and 70.19 %. From the mean dimensions they give 6.835 mm and 70.03 %:
    # the paper's values are most likely means over the 300 seeds of per-seed values (a mean of ratios is
    # not the ratio of means), so the tolerance is the size of that averaging effect, not rounding.
    assert d.equivalent_diameter_mm == pytest.approx(6.83, abs=0.01)
    assert 100 * d.sphericity == pytest.approx(70.19, abs=0.3)


def test_dimensions_validation_names_field():
    with pytest.raises(ValueError, match="width_mm"):
        BeanDimensions(9.76, -1.0, 5.39)


def test_ellipsoid_mesh_is_watertight_with_ellipsoid_volume():
    d = BeanDimensions(9.76, 6.07, 5.39)
    mesh = ellipsoid_mesh(d)
    assert mesh.is_watertight
    # A level-4 icosphere under-fills the smooth ellipsoid by about 0.2 %.
    assert mesh.volume == pytest.approx(d.ellipsoid_volume_mm3, rel=0.005)
    assert d.ellipsoid_volume_mm3 == pytest.approx(167.2, abs=0.05)  # docs/paper-notes.md erratum 8


def test_union_of_one_sphere_is_analytic():
    r = 3.0
    vol, cen, inertia = union_mass_properties(np.zeros((1, 3)), np.array([r]), spacing_mm=0.05)
    exact_v = 4 / 3 * math.pi * r ** 3
    # Midpoint voxel error at 0.05 mm on a 3 mm sphere is well below 0.3 %.
    assert vol == pytest.approx(exact_v, rel=0.003)
    assert np.allclose(cen, 0, atol=1e-6)
    assert np.allclose(np.diag(inertia), 0.4 * exact_v * r ** 2, rtol=0.005)


def test_overlap_is_counted_once():
    # Two unit... spheres of radius 2 mm with centres 2 mm apart: union = 2 spheres - lens.
    r, d = 2.0, 2.0
    lens = math.pi * (4 * r + d) * (2 * r - d) ** 2 / 12
    exact = 2 * 4 / 3 * math.pi * r ** 3 - lens
    vol, _, _ = union_mass_properties(np.array([[-1.0, 0, 0], [1.0, 0, 0]]), np.array([r, r]), spacing_mm=0.04)
    assert vol == pytest.approx(exact, rel=0.003)
    assert vol < 2 * 4 / 3 * math.pi * r ** 3 * 0.9  # a double count would be 19 % larger


def test_clump_fit_quality_on_paper_bean():
    fit = fit_clump(ellipsoid_mesh(BeanDimensions(9.76, 6.07, 5.39)), 12)
    q = fit.quality()
    # The targets: volume within 3 %, each principal moment within 5 %.
    assert abs(q["volume_error_pct"]) < 3.0
    assert all(abs(e) < 5.0 for e in q["inertia_errors_pct"])
    # A round row cannot follow the 6.07 x 5.39 mm section: at least (6.07-5.39)/2 ~ 0.3 mm off somewhere,
    # and a sound fit should not be much worse than that.
    assert 0.2 < q["max_surface_deviation_mm"] < 0.6
    assert fit.clump.n_spheres == 12
    # Centres on the long axis, inside the bean.
    assert np.all(np.abs(fit.clump.centres[:, 0]) < 9.76 / 2)
    assert np.allclose(fit.clump.centres[:, 1:], 0)


def test_mass_sources_reported_and_differ_as_noted():
    model = build_bean_model(BeanSpec())
    rep = model.mass_report()
    assert rep["mass_used"] == "density"
    assert rep["mass_from_thousand_seed_weight_g"] == pytest.approx(0.2492)
    # Clump volume ~ ellipsoid volume (167 mm^3) x 1363.6 kg/m^3 = 0.228 g; docs/paper-notes.md erratum 8 says 8.5 % apart
    # for the exact ellipsoid (the clump's volume differs from it by its fit error, < 1 %).
    assert rep["mass_from_density_g"] == pytest.approx(0.228, rel=0.01)
    assert -10.0 < rep["density_vs_weighed_pct"] < -7.5
    tsw = build_bean_model(BeanSpec(mass_source="thousand_seed_weight"))
    assert tsw.mass_kg == pytest.approx(0.2492e-3)


def test_bean_spec_rejects_bad_mass_source():
    with pytest.raises(ValueError, match="mass_source"):
        BeanSpec(mass_source="guess")


def test_load_mesh_rejects_open_mesh(tmp_path):
    mesh = trimesh.creation.icosphere()
    open_mesh = trimesh.Trimesh(mesh.vertices, mesh.faces[:-3])
    path = tmp_path / "holey.stl"
    open_mesh.export(path)
    with pytest.raises(ValueError, match="not watertight"):
        load_mesh(path)


def test_load_mesh_reads_scanned_bean_in_metres(tmp_path):
    mesh = ellipsoid_mesh(BeanDimensions(9.76, 6.07, 5.39))
    mesh.apply_scale(1e-3)
    path = tmp_path / "bean.stl"
    mesh.export(path)
    loaded = load_mesh(path, units_per_mm=1e-3)
    assert loaded.extents[0] == pytest.approx(9.76, rel=1e-3)
    with pytest.raises(ValueError, match="no such file"):
        load_mesh(tmp_path / "missing.stl")
