"""The calibrated bean in a user's world and exported (calibration.use, `beancal export`, examples/seed_meter.py)."""
import ast
import csv
import io
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from beans import ContactPair, ContactParams, UnrepresentableContact, solve_body_coefficients
from calibration import InputError
from calibration.cli import main
from calibration.data.paper import paper_params
from calibration.use import calibrated_bean, solve_materials
from calibration.use.export import export, liggghts_files, load_bean_urdf, template_dict, yade_script

ROOT = Path(__file__).resolve().parent.parent
PLASTIC = {"restitution": 0.6, "static_friction": 0.35, "rolling_friction": 0.05}


def test_every_declared_pair_is_what_bullet_will_use_and_the_steel_is_solved_as_the_rigs_solve_it():
    bean = calibrated_bean(None, materials={"plastic": PLASTIC})
    pairs = bean.pair_values()
    p = paper_params()
    for name, want in (("bean-bean", p.bean_bean), ("bean-steel", p.bean_steel),
                       ("bean-plastic", ContactPair(**PLASTIC))):
        got = pairs[name]
        # Exact up to float rounding: the per-body values are solved, not fitted.
        assert got["friction"] == pytest.approx(want.static_friction, rel=1e-12)
        assert got["restitution"] == pytest.approx(want.restitution, rel=1e-12)
        assert got["rolling_friction"] == pytest.approx(want.rolling_friction, rel=1e-12)
    rigs = solve_body_coefficients(p, bean.model.rolling_radius_m)
    assert (bean.bean_values.friction, bean.bean_values.restitution, bean.bean_values.rolling_friction_m) == (
        rigs.bean_friction, rigs.bean_restitution, rigs.bean_rolling_friction_m)
    s = bean.body_values("steel")
    assert (s.friction, s.restitution, s.rolling_friction_m) == (rigs.steel_friction, rigs.steel_restitution,
                                                                  rigs.steel_rolling_friction_m)


def test_a_material_bullet_cannot_represent_is_refused_naming_its_pair():
    with pytest.raises(UnrepresentableContact, match=r"bean_rubber\.rolling_friction = 0\.001 .* smallest reproducible "
                                                     r"bean_rubber\.rolling_friction"):
        solve_materials(paper_params().bean_bean, {"rubber": ContactPair(0.5, 0.9, 0.001)}, 0.00286)


@pytest.mark.parametrize("materials, message", [
    ({"plastic": {"restitution": 0.6}}, "material plastic: missing static_friction, rolling_friction"),
    ({"plastic": {**PLASTIC, "stiffness": 1}}, "unknown key 'stiffness'"),
    ({"plastic": {**PLASTIC, "restitution": 1.5}}, r"bean_plastic\.restitution"),
    ({"Steel 2": PLASTIC}, "lower-case letters"),
    ({"steel": PLASTIC}, "not bean or steel"),
])
def test_a_bad_material_names_the_field(materials, message):
    with pytest.raises(InputError, match=message):
        calibrated_bean(None, materials=materials)


def test_provenance_says_which_values_were_calibrated_and_which_filled_or_declared(tmp_path):
    steel = tmp_path / "steel-calibration.json"
    steel.write_text(json.dumps({"params": {"bean_steel.restitution": 0.51, "bean_steel.static_friction": 0.45,
                                            "bean_steel.rolling_friction": 0.07},
                                 "steps": [], "seed_stream": 3, "version": "0.1.0"}))
    bean = calibrated_bean(steel, materials={"plastic": PLASTIC})
    v = bean.provenance["values"]
    assert bean.pairs["steel"] == ContactPair(0.51, 0.45, 0.07)
    assert v["bean_steel.restitution"] == "calibrated (calibrate steel)"
    assert v["bean_bean.static_friction"].startswith("the paper's calibrated value")
    assert v["bean_plastic.rolling_friction"] == "declared by the user (not calibrated)"
    assert bean.provenance["seeds"] == {"seed_stream": 3} and bean.provenance["written_by"] == "calibrate steel"
    assert len(bean.provenance["sha256"]) == 64
    with_effect = tmp_path / "effect.json"
    with_effect.write_text(json.dumps({"effects.cohesion.strength": 0.1}))
    with pytest.raises(InputError, match="sets effects"):
        calibrated_bean(with_effect)


def test_a_users_world_gets_the_per_body_values_it_was_given():
    bean = calibrated_bean(None, materials={"plastic": PLASTIC})
    with bean.world() as world:
        c = world.client
        part = c.createMultiBody(0, c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.05, 0.05, 0.005]))
        bean.apply_material(c, part, "plastic")
        body = bean.create(c, position_m=(0, 0, 0.05))
        info_part, info_bean = c.getDynamicsInfo(part, -1), c.getDynamicsInfo(body, -1)
    v, b = bean.body_values("plastic"), bean.bean_values
    assert info_part[1] == pytest.approx(v.friction) and info_part[5] == pytest.approx(v.restitution)
    assert info_part[6] == pytest.approx(v.rolling_friction_m)
    assert info_bean[0] == pytest.approx(bean.model.mass_kg) and info_bean[1] == pytest.approx(b.friction)
    with pytest.raises(ValueError, match="material 'rubber': not declared"):
        bean.body_values("rubber")


def test_the_urdf_bean_drops_exactly_as_the_rigs_bean(tmp_path, monkeypatch):
    """The round trip: the drop rig (with the bean-bean per-body values a machine's world has) reads the same
    rebound on the same seeds with the bean loaded from the exported URDF as with its own body factory. Equal to
    1e-9 mm: the same compound of spheres, mass, inertia and coefficients step for step."""
    import rigs.drop as drop
    bean = calibrated_bean(None)
    export(bean, tmp_path, ["urdf"])

    class MachineDrop(drop.DropRig):
        bean_bean_contacts = True

    rig, params = MachineDrop(drop_height_mm=100.0), paper_params()
    own = [rig.run(params, seed=s).values["rebound_mm"] for s in range(3)]
    monkeypatch.setattr(drop, "create_bean_body", lambda c, model, coeffs, *, position_m, orientation_xyzw:
                        load_bean_urdf(c, tmp_path / "bean.urdf", position_m, orientation_xyzw))
    loaded = [rig.run(params, seed=s).values["rebound_mm"] for s in range(3)]
    assert loaded == pytest.approx(own, abs=1e-9)
    assert len(set(np.round(own, 3))) == 3   # three different drops, not one number three times


def _union_mc(spheres: np.ndarray, n: int, seed: int = 0):
    """Volume and principal moments of a union of spheres by Monte Carlo (independent of beans.clump)."""
    rng = np.random.default_rng(seed)
    lo, hi = (spheres[:, :3] - spheres[:, 3:]).min(0), (spheres[:, :3] + spheres[:, 3:]).max(0)
    pts = rng.uniform(lo, hi, (n, 3))
    inside = np.zeros(n, bool)
    for x, y, z, r in spheres:
        inside |= ((pts - [x, y, z]) ** 2).sum(1) <= r * r
    vol = np.prod(hi - lo) * inside.mean()
    q = pts[inside]
    q = q - q.mean(0)
    per = vol / len(q)
    moments = [per * (q[:, 1] ** 2 + q[:, 2] ** 2).sum(), per * (q[:, 0] ** 2 + q[:, 2] ** 2).sum(),
               per * (q[:, 0] ** 2 + q[:, 1] ** 2).sum()]
    return vol, np.array(moments)


def test_the_templates_carry_the_clumps_volume_mass_and_inertia(tmp_path):
    bean = calibrated_bean(None)
    paths = {p.name: p for p in export(bean, tmp_path)}
    tpl = json.loads(paths["bean-template.json"].read_text())
    rows = list(csv.DictReader(io.StringIO(paths["bean-spheres.csv"].read_text())))
    spheres = np.array([[float(r[k]) for k in ("x_m", "y_m", "z_m", "radius_m")] for r in rows])
    assert len(spheres) == 12 == len(tpl["bean"]["spheres_m"])
    # The union volume (overlaps once) as the clump report computes it from the spheres.
    from beans.clump import union_mass_properties
    union_mm3 = union_mass_properties(bean.model.centres_m * 1e3, bean.model.radii_m * 1e3)[0]
    assert tpl["volume_m3"] == pytest.approx(union_mm3 * 1e-9, rel=1e-9)
    # Monte Carlo over the exported spheres alone: 400 000 points put the volume within ~0.3 % and the moments
    # within ~1 % (one sd); 2 % and 4 % allow for that and for the box-sampling's clumping.
    vol, moments = _union_mc(spheres, 400_000)
    assert vol == pytest.approx(tpl["volume_m3"], rel=0.02)
    density = tpl["bean"]["mass_kg"] / tpl["volume_m3"]
    assert density * moments == pytest.approx(np.array(tpl["bean"]["inertia_kg_m2"]), rel=0.04)
    lig = liggghts_files(bean)
    assert lig["bean_spheres.txt"].count("\n") == 12
    dens = float(lig["in.bean_template"].split("density constant ")[1].split()[0])
    assert dens * tpl["volume_m3"] == pytest.approx(bean.model.mass_kg, rel=1e-5)
    ast.parse(yade_script(bean))      # valid Python (yade itself is not a dependency)
    assert template_dict(bean)["transfers"].startswith("Geometry")


def test_export_command_writes_every_format_and_refuses_bad_input(tmp_path, capsys):
    assert main(["export", "--out", str(tmp_path / "x"), "--material",
                 "plastic:restitution=0.6,static_friction=0.35,rolling_friction=0.05"]) == 0
    out = capsys.readouterr().out
    assert "bean_plastic: 0.6, 0.35, 0.05  (declared by the user (not calibrated))" in out
    assert sorted(p.name for p in (tmp_path / "x").rglob("*") if p.is_file()) == [
        "bean-spheres.csv", "bean-template.json", "bean.urdf", "bean_clump.py", "bean_spheres.txt", "in.bean_template"]
    assert main(["export", "--out", str(tmp_path / "y"), "--format", "urdf,stl"]) == 2
    assert "--format 'urdf,stl'" in capsys.readouterr().err
    assert main(["export", "--out", str(tmp_path / "y"), "--material", "rubber:restitution=0.5,static_friction=0.9,"
                 "rolling_friction=0.001"]) == 2
    assert "bean_rubber.rolling_friction" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "missing.json"), "--out", str(tmp_path / "y")]) == 2


def _example():
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        import seed_meter
    finally:
        sys.path.pop(0)
    return seed_meter


def test_the_seed_meter_example_is_short_user_code_on_the_public_api():
    import tokenize
    src = (ROOT / "examples" / "seed_meter.py").read_text()
    tree = ast.parse(src)
    docs = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef)) and isinstance(node.body[0], ast.Expr) \
                and isinstance(node.body[0].value, ast.Constant):
            docs.update(range(node.body[0].lineno, node.body[0].end_lineno + 1))
    code = set()
    for tok in tokenize.generate_tokens(io.StringIO(src).readline):
        if tok.type not in (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
                            tokenize.ENDMARKER):
            code.update(range(tok.start[0], tok.end[0] + 1))
    assert len(code - docs) < 100
    imported = {a.name if isinstance(n, ast.Import) else n.module for n in ast.walk(tree)
                if isinstance(n, (ast.Import, ast.ImportFrom)) for a in n.names}
    assert imported <= {"argparse", "math", "numpy", "beans", "calibration.use", "matplotlib", "matplotlib.pyplot"}


def test_the_seed_meter_counts_every_bean_it_discharges_at_small_size():
    """30 beans, 6 cells after the first turn at 4 rad/s on the 12-sphere bean: the shares are of whole cells
    (multiples of 1/6) and sum to 1, and a bean never sits in a cell as two (a 7.5 x 11.5 mm cell holds one
    6.07 x 9.76 mm bean lying flat; the strike-off clears the plate by 1 mm)."""
    sm = _example()
    bean = calibrated_bean(None, materials={"plastic": sm.PLASTIC})
    share = sm.fill(bean, 4.0, n_beans=30, n_cells=6, seed=1)
    assert sum(share.values()) == pytest.approx(1.0)
    assert all(math.isclose(v * 6, round(v * 6)) for v in share.values())
    assert share[1] >= 0.5     # a working meter: most cells leave with one bean (0.875 at 80 beans, 24 cells)


def test_params_source_in_a_result_is_carried(tmp_path):
    p = tmp_path / "r.json"
    p.write_text(json.dumps({"params": ContactParams(ContactPair(0.4, 0.5, 0.1), ContactPair(0.5, 0.45, 0.07)).as_dict(),
                             "params_source": {"bean_bean.restitution": "calibrated here (waves)"}}))
    assert calibrated_bean(p).provenance["values"]["bean_bean.restitution"] == "calibrated here (waves)"
