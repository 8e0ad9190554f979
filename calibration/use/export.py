"""The calibrated bean as files other tools take: a URDF for PyBullet (and any URDF reader), a neutral sphere
template (JSON and CSV, SI units), and particle templates for LIGGGHTS (multisphere) and Yade (clump).

What transfers and what does not (TRANSFERS, written into every file): the clump's geometry, mass and principal
inertia are the bean's and carry to any multi-sphere engine as they are. The contact coefficients are PyBullet's:
Bullet's rigid contacts with per-body products, an impulse restitution and a rolling-friction torque bound, at the
engine settings listed. A soft-sphere engine (Hertz-Mindlin in LIGGGHTS or EDEM, Yade's visco-elastic law) turns
the same coefficients into other behaviour, so they are a starting point there: recalibrate with the same bench
data in that engine (the rigs' bench values are in assets/paper.toml).
"""
from __future__ import annotations

import json
from pathlib import Path
from xml.sax.saxutils import quoteattr

from beans.atomic import write_atomically
from calibration.data.paper import paper_data
from calibration.use.bean import CalibratedBean, bean_volume_m3

FORMATS = ("urdf", "json", "csv", "liggghts", "yade")
TRANSFERS = ("Geometry (sphere centres and radii), mass and principal inertia transfer to any multi-sphere engine as "
             "they are. The contact coefficients are PyBullet's (per-body values whose products Bullet uses per "
             "contact, impulse restitution, a rolling-friction torque bound r x normal force, at the engine settings "
             "given); in a soft-sphere engine (LIGGGHTS, EDEM, Yade) they are a starting point: recalibrate there with "
             "the same bench data.")


def urdf_text(bean: CalibratedBean, name: str = "calibrated_bean") -> str:
    """One rigid link: the clump's spheres as collision (and visual) shapes, its mass and principal inertia at the
    link's origin (the centre of mass; body frame = principal frame), and the bean's per-body coefficients."""
    m, v = bean.model, bean.bean_values
    ixx, iyy, izz = (float(x) for x in m.inertia_kg_m2)
    spheres = "".join(
        f'    <collision><origin xyz="{c[0]:.17g} {c[1]:.17g} {c[2]:.17g}"/><geometry><sphere radius="{r:.17g}"/>'
        f"</geometry></collision>\n"
        f'    <visual><origin xyz="{c[0]:.17g} {c[1]:.17g} {c[2]:.17g}"/><geometry><sphere radius="{r:.17g}"/>'
        f"</geometry></visual>\n" for c, r in zip(m.centres_m, m.radii_m))
    note = TRANSFERS.replace("--", "-")
    return (f'<?xml version="1.0"?>\n<!-- beancal export: {note} Load with useMaximalCoordinates=True and '
            "flags=URDF_USE_INERTIA_FROM_FILE, then set linearDamping=0, angularDamping=0 and disable sleeping "
            "(calibration.use.export.load_bean_urdf does all three). Units: m, kg. -->\n"
            f"<robot name={quoteattr(name)}>\n  <link name=\"bean\">\n"
            f'    <contact><lateral_friction value="{v.friction:.17g}"/><rolling_friction value="{v.rolling_friction_m:.17g}"/>'
            f'<spinning_friction value="0"/><restitution value="{v.restitution:.17g}"/></contact>\n'
            f'    <inertial><origin xyz="0 0 0"/><mass value="{m.mass_kg:.17g}"/>'
            f'<inertia ixx="{ixx:.17g}" iyy="{iyy:.17g}" izz="{izz:.17g}" ixy="0" ixz="0" iyz="0"/></inertial>\n'
            f"{spheres}  </link>\n</robot>\n")


def load_bean_urdf(client, path, position_m, orientation_xyzw=(0.0, 0.0, 0.0, 1.0)) -> int:
    """A bean from an exported URDF, set up as the rigs' body factory sets theirs (beans.create_bean_body): a
    maximal-coordinates rigid body with the file's inertia, no damping, no sleeping."""
    body = client.loadURDF(str(path), basePosition=list(map(float, position_m)),
                           baseOrientation=list(map(float, orientation_xyzw)), useMaximalCoordinates=True,
                           flags=client.URDF_USE_INERTIA_FROM_FILE)
    client.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0,
                          activationState=client.ACTIVATION_STATE_DISABLE_SLEEPING)
    return body


def template_dict(bean: CalibratedBean) -> dict:
    """The neutral template: the calibrated bean's dict (SI units) with its volume and what transfers."""
    return {"format": "beancal sphere template 1", "units": "SI (m, kg, s)",
            "volume_m3": bean_volume_m3(bean.model), **bean.to_dict(), "transfers": TRANSFERS}


def spheres_csv(bean: CalibratedBean) -> str:
    m = bean.model
    rows = "".join(f"{c[0]:.17g},{c[1]:.17g},{c[2]:.17g},{r:.17g}\n" for c, r in zip(m.centres_m, m.radii_m))
    return "x_m,y_m,z_m,radius_m\n" + rows


def liggghts_files(bean: CalibratedBean) -> dict[str, str]:
    """bean_spheres.txt (x y z r, m) and in.bean_template: the multisphere template and the per-type-pair
    coefficients (type 1 bean, 2 steel; the paper's Young's moduli and Poisson ratios, Table 1)."""
    m, mats = bean.model, paper_data()["materials"]
    spheres = "".join(f"{c[0]:.17g} {c[1]:.17g} {c[2]:.17g} {r:.17g}\n" for c, r in zip(m.centres_m, m.radii_m))
    bb, bs = bean.bean_bean, bean.pairs["steel"]
    # Steel on steel never meets in a seed machine's walls; LIGGGHTS needs a value: the bean-steel one.
    pair = {k: (getattr(bb, k), getattr(bs, k), getattr(bs, k), getattr(bs, k))
            for k in ("restitution", "static_friction", "rolling_friction")}
    density = m.mass_kg / bean_volume_m3(m)
    text = "\n".join([
        "# beancal export: the calibrated bean as a LIGGGHTS multisphere template (SI units).",
        "# " + TRANSFERS,
        f"# Provenance: {json.dumps(bean.provenance.get('source'))}, beancal {bean.provenance.get('package_version')}.",
        "# The clump's mass is the union's (overlaps once): density below = mass / union volume.",
        "pair_style gran model hertz tangential history rolling_friction cdt",
        "pair_coeff * *",
        "fix m1 all property/global youngsModulus peratomtype "
        f"{mats['bean']['elastic_modulus_mpa'] * 1e6:.6g} {mats['steel']['elastic_modulus_mpa'] * 1e6:.6g}",
        f"fix m2 all property/global poissonsRatio peratomtype {mats['bean']['poisson_ratio']} {mats['steel']['poisson_ratio']}",
        "fix m3 all property/global coefficientRestitution peratomtypepair 2 " + " ".join(f"{v:.6g}" for v in pair["restitution"]),
        "fix m4 all property/global coefficientFriction peratomtypepair 2 " + " ".join(f"{v:.6g}" for v in pair["static_friction"]),
        "fix m5 all property/global coefficientRollingFriction peratomtypepair 2 "
        + " ".join(f"{v:.6g}" for v in pair["rolling_friction"]),
        f"fix pts1 all particletemplate/multisphere 15485863 atom_type 1 density constant {density:.6g} "
        f"nspheres {len(m.radii_m)} ntry 1000000 spheres file bean_spheres.txt scale 1.0 type 1",
        "fix pdd1 all particledistribution/discrete 32452843 1 pts1 1.0", ""])
    return {"bean_spheres.txt": spheres, "in.bean_template": text}


def yade_script(bean: CalibratedBean) -> str:
    """A Yade script defining the bean's material and ``add_bean(position, orientation)``: a clump of the spheres
    whose mass and inertia are set to the union's (Yade's own sum counts overlaps twice)."""
    m, bb, bs = bean.model, bean.bean_bean, bean.pairs["steel"]
    spheres = ",\n    ".join(f"(({c[0]:.17g}, {c[1]:.17g}, {c[2]:.17g}), {r:.17g})" for c, r in zip(m.centres_m, m.radii_m))
    density = m.mass_kg / bean_volume_m3(m)
    ixx, iyy, izz = (float(x) for x in m.inertia_kg_m2)
    return f'''# beancal export: the calibrated bean as a Yade clump (SI units). Run inside yade (yade -x this.py, or exec()).
# {TRANSFERS}
# Provenance: {json.dumps(bean.provenance.get("source"))}, beancal {bean.provenance.get("package_version")}.
from math import atan
from yade import *  # noqa: F401,F403  (O, Vector3, Quaternion, the material classes, as yade's own scripts have them)
from yade.utils import sphere

SPHERES_M = [
    {spheres},
]
MASS_KG = {m.mass_kg:.17g}
INERTIA_KG_M2 = Vector3({ixx:.17g}, {iyy:.17g}, {izz:.17g})   # principal, body frame = the spheres' frame
# ViscElMat per material; the per-pair values go through ip2() below (Yade would otherwise combine the two
# materials' en and friction angles by its own rule). Rolling resistance (ViscElMat mR, mRtype=1: a constant
# torque mR R F_n, as PyBullet's and EDEM's) is left out: on this clump in Yade 2023.02a it blew the bean up on
# its first impact. Add it back once tested in your version.
MU_R = {{"bean-bean": {bb.rolling_friction:.6g}, "bean-steel": {bs.rolling_friction:.6g}}}
BEAN = O.materials.append(ViscElMat(en={bb.restitution:.6g}, et={bb.restitution:.6g}, frictionAngle=atan({bb.static_friction:.6g}),
                                    density={density:.6g}, tc=1e-4, label="bean"))
STEEL = O.materials.append(ViscElMat(en={bs.restitution:.6g}, et={bs.restitution:.6g}, frictionAngle=atan({bs.static_friction:.6g}),
                                     density=7800, tc=1e-4, label="steel"))


def ip2():
    """The contact functor with the calibration's per-pair restitution and friction."""
    pairs = ((BEAN, BEAN, {bb.restitution:.6g}, atan({bb.static_friction:.6g})), (BEAN, STEEL, {bs.restitution:.6g}, atan({bs.static_friction:.6g})))
    return Ip2_ViscElMat_ViscElMat_ViscElPhys(en=MatchMaker(matches=[(a, b, e) for a, b, e, _ in pairs]),
                                              et=MatchMaker(matches=[(a, b, e) for a, b, e, _ in pairs]),
                                              frictAngle=MatchMaker(matches=[(a, b, f) for a, b, _, f in pairs]))


def add_bean(position, orientation=Quaternion.Identity):
    """One bean at ``position`` (its centre of mass, m); returns the clump's id."""
    position = Vector3(*position)
    parts = [sphere(position + orientation * Vector3(*c), r, material=BEAN) for c, r in SPHERES_M]
    clump, _ = O.bodies.appendClumped(parts)
    # Yade sums its members' masses and inertias (overlaps twice) and keeps the clump in its own principal frame,
    # whose axes are the spheres' frame's in some order: give each axis the bean's moment of the same rank.
    state = O.bodies[clump].state
    rank = sorted(range(3), key=lambda i: state.inertia[i])
    moments = sorted(INERTIA_KG_M2)
    inertia = Vector3(0, 0, 0)
    for k, i in enumerate(rank):
        inertia[i] = moments[k]
    state.inertia, state.mass = inertia, MASS_KG
    return clump
'''


def export(bean: CalibratedBean, out_dir, formats=FORMATS) -> list[Path]:
    """Write the asked formats into ``out_dir`` (each file whole or not at all); returns the paths."""
    unknown = [f for f in formats if f not in FORMATS]
    if unknown:
        raise ValueError(f"format {unknown[0]!r}: one of {', '.join(FORMATS)}")
    out = Path(out_dir)
    files: dict[str, str] = {}
    if "urdf" in formats:
        files["bean.urdf"] = urdf_text(bean)
    if "json" in formats:
        files["bean-template.json"] = json.dumps(template_dict(bean), indent=1) + "\n"
    if "csv" in formats:
        files["bean-spheres.csv"] = spheres_csv(bean)
    if "liggghts" in formats:
        files.update({f"liggghts/{k}": v for k, v in liggghts_files(bean).items()})
    if "yade" in formats:
        files["yade/bean_clump.py"] = yade_script(bean)
    paths = []
    for rel, text in files.items():
        path = out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(path, text)
        paths.append(path)
    return paths
