"""`beancal export`: the calibrated bean as a URDF, a sphere template and LIGGGHTS / Yade particle templates."""
from __future__ import annotations

from calibration.cli.common import UsageError, add_json_option, input_errors, output_dir, print_json
from calibration.data.keyvalue import parse_pairs


def add_parsers(sub) -> None:
    from calibration.use.export import FORMATS
    p = sub.add_parser("export", help="the calibrated bean as URDF, sphere template, LIGGGHTS and Yade templates",
                       description="Write the calibrated bean of a result file (reproduce.json, steel- or "
                                   "bean-calibration.json, a params file; none: the paper's calibrated values) for "
                                   "a PyBullet world of your own and for other DEM engines. Geometry, mass and "
                                   "inertia transfer as they are; the coefficients are PyBullet's.")
    p.add_argument("result", nargs="?", default=None, metavar="RESULT.json",
                   help="a beancal result or params file (default: the paper's calibrated values)")
    p.add_argument("--out", default="beancal-export", metavar="DIR", help="folder to write (default beancal-export)")
    p.add_argument("--format", default=",".join(FORMATS), metavar="F,F,...",
                   help=f"any of {', '.join(FORMATS)} (default: all)")
    p.add_argument("--material", action="append", default=[], metavar="NAME:restitution=E,static_friction=MU,"
                   "rolling_friction=MUR", help="a material of your machine with its bean-material values "
                   "(dimensionless); repeatable")
    add_json_option(p, "the calibrated bean (SI units, provenance) and the files written")
    p.set_defaults(handler=cmd_export)


def parse_material(text: str) -> tuple[str, dict]:
    from calibration.use.load import PAIR_KEYS
    name, sep, rest = text.partition(":")
    if not sep or not name.strip():
        raise UsageError(f"--material {text!r}: give NAME:restitution=E,static_friction=MU,rolling_friction=MUR")
    return name.strip(), parse_pairs(rest, what=f"--material {name.strip()}", keys=PAIR_KEYS,
                                     form="NAME:KEY=VALUE,...",
                                     example=f"{name.strip()}:restitution=0.6,static_friction=0.35,rolling_friction=0.05")


def cmd_export(args) -> int:
    from calibration.use import calibrated_bean
    from calibration.use.export import FORMATS, export, template_dict
    from calibration.use.render import format_bean
    formats = [f.strip() for f in args.format.split(",") if f.strip()]
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        raise UsageError(f"--format {args.format!r}: give one or more of {', '.join(FORMATS)}, comma-separated")
    materials = dict(parse_material(m) for m in args.material)
    out = output_dir(args.out, "--out")
    with input_errors():
        bean = calibrated_bean(args.result, materials=materials)
    paths = export(bean, out, formats)
    if args.json:
        print_json({**template_dict(bean), "files": [str(p) for p in paths]})
    else:
        print(format_bean(bean, paths))
    return 0
