"""The ``beancal`` command.

Exit codes: 0 success, 1 every run failed in the engine, 2 bad input (unknown key, value out of range, ...).
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from rigs import RIGS
from rigs.contract import package_version


class UsageError(Exception):
    """Bad input from the user: printed as one line and exit code 2."""


def _keys_epilog() -> str:
    from calibration.settings import key_help
    lines = ["keys for --set (dotted; defaults from the embedded paper data):"]
    for rig_name in sorted(RIGS):
        lines.append(f"  rig {rig_name}:")
        for key, text in key_help(rig_name).items():
            lines.append(f"    {key:34s} {text}")
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="beancal",
        description="Calibrate DEM contact parameters of seeds (white kidney beans) on PyBullet: "
                    "recreate bench tests in headless simulation and compare with measurements.",
        epilog=_keys_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"beancal {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser("run", help="simulate one bench test, repeated with consecutive seeds",
                         description="Simulate one bench test with the paper's defaults, overridden by --set.",
                         epilog=_keys_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    run.add_argument("rig", choices=sorted(RIGS), help="which bench test")
    run.add_argument("--set", dest="assignments", action="append", default=[], metavar="KEY=VALUE",
                     help="override a parameter or setup key (repeatable); keys listed below")
    run.add_argument("--seed", type=int, default=0, help="seed of the first repeat (default 0)")
    run.add_argument("--repeats", type=int, default=10, help="number of repeats, seeds seed..seed+N-1 (default 10)")
    run.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    run.set_defaults(handler=cmd_run)

    bean = sub.add_parser("bean", help="fit the sphere clump to the bean and report its quality",
                          description="Fit N spheres to the bean (paper's mean size unless set) and report "
                                      "volume, inertia and surface errors and both masses.",
                          epilog=_keys_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    bean.add_argument("--set", dest="assignments", action="append", default=[], metavar="bean.KEY=VALUE",
                      help="override a bean key (bean.length_mm, bean.n_spheres, ...)")
    bean.add_argument("--figure", metavar="OUT.png", help="write a picture of the clump over the bean")
    bean.add_argument("--json", action="store_true", help="print one JSON object")
    bean.set_defaults(handler=cmd_bean)
    return parser


def cmd_bean(args) -> int:
    from beans import build_bean_model
    from calibration.settings import build, parse_assignment
    try:
        assignments = dict(parse_assignment(a) for a in args.assignments)
        bad = [k for k in assignments if not k.startswith("bean.")]
        if bad:
            raise ValueError(f"unknown key {bad[0]!r} for beancal bean; only bean.* keys are allowed")
        rig, _ = build("drop", assignments)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    model = build_bean_model(rig.bean)
    report = {"bean": rig.bean.as_dict(), "clump_fit": model.fit.quality(), "mass": model.mass_report(),
              "spheres": {"centres_mm": [list(c) for c in model.fit.clump.centres_mm],
                          "radii_mm": list(model.fit.clump.radii_mm)},
              "version": package_version()}
    if args.figure:
        from calibration.figures import clump_figure
        clump_figure(model, args.figure)
        report["figure"] = args.figure
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        q, m = report["clump_fit"], report["mass"]
        print(f"{q['n_spheres']}-sphere clump for a {rig.bean.length_mm} x {rig.bean.width_mm} x "
              f"{rig.bean.thickness_mm} mm bean")
        print(f"  volume error            {q['volume_error_pct']:+.2f} %  ({q['clump_volume_mm3']:.1f} vs "
              f"{q['mesh_volume_mm3']:.1f} mm^3)")
        print("  principal inertia errors " + ", ".join(f"{e:+.2f} %" for e in q["inertia_errors_pct"]))
        print(f"  max surface deviation   {q['max_surface_deviation_mm']:.3f} mm")
        print(f"  rolling radius R        {q['rolling_radius_mm']:.3f} mm (rolling friction length = mu_r * R)")
        print(f"  mass from density       {m['mass_from_density_g']:.4f} g "
              f"({m['density_vs_weighed_pct']:+.1f} % of the weighed mass)")
        print(f"  mass from 1000-seed wt  {m['mass_from_thousand_seed_weight_g']:.4f} g")
        print(f"  mass used               {m['mass_used_g']:.4f} g ({m['mass_used']})")
        if args.figure:
            print(f"  figure                  {args.figure}")
    return 0


def cmd_run(args) -> int:
    from calibration.settings import build, parse_assignment
    if args.repeats < 1:
        raise UsageError(f"--repeats = {args.repeats}: must be >= 1")
    if args.seed < 0:
        raise UsageError(f"--seed = {args.seed}: must be >= 0")
    try:
        assignments = dict(parse_assignment(a) for a in args.assignments)
        rig, params = build(args.rig, assignments)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    seeds = list(range(args.seed, args.seed + args.repeats))
    observations = [rig.run(params, seed=s) for s in seeds]
    summary = summarise(rig, params, seeds, observations)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_table(summary))
    return 0 if any(o.ok for o in observations) else 1


def summarise(rig, params, seeds, observations) -> dict:
    obs_summary = {}
    for name in rig.observables:
        values = [o.values[name] if o.ok else None for o in observations]
        ok = np.array([v for v in values if v is not None], float)
        obs_summary[name] = {
            "values": values,
            "mean": float(ok.mean()) if len(ok) else None,
            "std": float(ok.std(ddof=1)) if len(ok) > 1 else None,
        }
    return {
        "rig": rig.name,
        "setup": rig.setup(),
        "params": params.as_dict(),
        "seeds": seeds,
        "observables": obs_summary,
        "failures": [{"seed": o.seed, "reason": o.reason} for o in observations if not o.ok],
        "version": package_version(),
    }


def format_table(summary: dict) -> str:
    names = list(summary["observables"])
    lines = [f"{summary['rig']} test, {len(summary['seeds'])} repeats (beancal {summary['version']})"]
    setup = {k: v for k, v in summary["setup"].items() if k != "bean"}
    lines.append("setup:  " + ", ".join(f"{k}={v}" for k, v in setup.items()))
    lines.append("params: " + ", ".join(f"{k}={v:g}" for k, v in summary["params"].items()))
    header = f"{'seed':>6}  " + "  ".join(f"{n:>16}" for n in names)
    lines += [header, "-" * len(header)]
    for i, seed in enumerate(summary["seeds"]):
        cells = []
        for n in names:
            v = summary["observables"][n]["values"][i]
            cells.append(f"{v:16.4f}" if v is not None else f"{'failed':>16}")
        lines.append(f"{seed:>6}  " + "  ".join(cells))
    lines.append("-" * len(header))
    for stat in ("mean", "std"):
        cells = []
        for n in names:
            v = summary["observables"][n][stat]
            cells.append(f"{v:16.4f}" if v is not None else f"{'-':>16}")
        lines.append(f"{stat:>6}  " + "  ".join(cells))
    for f in summary["failures"]:
        lines.append(f"seed {f['seed']} failed: {f['reason']}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except UsageError as exc:
        print(f"beancal: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
