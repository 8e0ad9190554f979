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
    run.add_argument("--jobs", type=int, default=1, help="worker processes for the repeats (default 1)")
    run.add_argument("--image", metavar="OUT.png", help="repose: save the first repeat's side image, annotated")
    run.add_argument("--heap", metavar="OUT.csv", help="repose: save the first repeat's settled heap, one row a bean: "
                                                      "centre x_mm, y_mm, z_mm and orientation quaternion qx..qw")
    run.set_defaults(handler=cmd_run)

    img = sub.add_parser("repose-image", help="angle of repose from a photo of a heap (the paper's image method)",
                         description="Grayscale, Otsu threshold, fill holes, largest outer contour, least-squares "
                                     "line on each flank (leaving out the top and the toe). Works whichever is "
                                     "darker, heap or background; the top edge of the photo must show background.")
    img.add_argument("photo", metavar="PHOTO")
    img.add_argument("--annotate", metavar="OUT.png", help="save the photo with the contour and fitted lines")
    img.add_argument("--json", action="store_true", help="print repose_deg and flanks_deg as JSON")
    img.set_defaults(handler=cmd_repose_image)

    sweep = sub.add_parser("sweep", help="run a rig over a parameter grid on all cores or a Dask cluster",
                           description="Run a rig over a full grid of --vary keys x --repeats seeds. Finished runs "
                                       "are cached by content, so an interrupted sweep restarted redoes nothing that "
                                       "finished; the tidy CSV has one row a run.",
                           epilog=_keys_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    sweep.add_argument("rig", choices=sorted(RIGS), help="which bench test")
    sweep.add_argument("--vary", action="append", default=[], metavar="KEY=LO:HI:N",
                       help="vary a key over N evenly spaced levels from LO to HI (repeatable: a full grid)")
    sweep.add_argument("--set", dest="assignments", action="append", default=[], metavar="KEY=VALUE",
                       help="fix a parameter or setup key (repeatable)")
    sweep.add_argument("--repeats", type=int, default=10, help="seeds per point, seed..seed+N-1 (default 10)")
    sweep.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    sweep.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    sweep.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="send the runs to a dask.distributed cluster")
    sweep.add_argument("--out", default=None, metavar="FILE.csv", help="results CSV (default beancal-sweep-RIG.csv)")
    sweep.add_argument("--cache", default=None, metavar="DIR",
                       help="run cache directory (default .beancal-cache beside the results file)")
    sweep.add_argument("--json", action="store_true", help="print the per-point summary as JSON")
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    sweep.set_defaults(handler=cmd_sweep)

    calibrate = sub.add_parser("calibrate", help="calibrate contact parameters against bench measurements")
    cal_sub = calibrate.add_subparsers(dest="target", required=True, metavar="TARGET")
    steel = cal_sub.add_parser(
        "steel", help="bean-steel restitution, static and rolling friction (drop, slide, roll tests)",
        description="The paper's single-factor bean-steel calibration: restitution (drop test), then static "
                    "friction (slide test), then rolling friction (roll test); each a 7-level x 10-repeat sweep, a "
                    "quadratic curve, its inverse at the measurement and a 10-repeat verification.")
    steel.add_argument("experiment", nargs="?", default=None, metavar="EXPERIMENT.toml",
                       help="bench measurements (schema of assets/paper.toml); default: the embedded paper data")
    steel.add_argument("--out", default="beancal-steel", metavar="DIR",
                       help="output folder for the JSON result, CSVs of every run and PNG curves (default beancal-steel)")
    steel.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    steel.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="send the runs to a dask.distributed cluster")
    steel.add_argument("--json", action="store_true", help="print the result as JSON")
    steel.add_argument("--no-progress", action="store_true", help="no progress bars")
    steel.add_argument("--with-effect", default=None, metavar="NAME[:KEY=VALUE,...]",
                       help="calibrate with this effect active (its parameters as given, defaults otherwise)")
    steel.add_argument("--effect-module", action="append", default=[], metavar="FILE.py",
                       help="load user-defined effects from a Python file")
    steel.set_defaults(handler=cmd_calibrate_steel)
    from calibration.commands_reproduce import add_parsers as add_reproduce_parsers
    add_reproduce_parsers(sub, cal_sub, UsageError)

    rsm = sub.add_parser("rsm", help="response-surface statistics on design tables")
    rsm_sub = rsm.add_subparsers(dest="rsm_command", required=True, metavar="ACTION")
    fit = rsm_sub.add_parser("fit", help="fit a full quadratic model with a Design-Expert-style ANOVA",
                             description="Fit y = b0 + sum bi xi + sum bij xi xj + sum bii xi^2 to a CSV design "
                                         "table; partial sums of squares in coded units, lack of fit against "
                                         "pure error from replicated runs.")
    fit.add_argument("table", metavar="TABLE.csv", help="CSV with a header; lines starting with # are comments")
    fit.add_argument("--factors", required=True, metavar="COL,COL,...", help="factor columns, in order (A, B, C, ...)")
    fit.add_argument("--response", required=True, metavar="COL", help="response column")
    fit.add_argument("--json", action="store_true", help="print coefficients, coded coefficients and ANOVA as JSON")
    fit.add_argument("--plots", metavar="DIR", help="write surface/contour and diagnostic PNGs here")
    fit.set_defaults(handler=cmd_rsm_fit)

    from calibration.commands_lab import add_parsers
    add_parsers(sub, UsageError, _keys_epilog)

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


def cmd_sweep(args) -> int:
    import itertools
    from pathlib import Path
    from calibration.settings import build, parse_assignment
    from calibration.sweep import RunCache, RunSpec, parse_vary, run_sweep
    if args.repeats < 1:
        raise UsageError(f"--repeats = {args.repeats}: must be >= 1")
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs = {args.jobs}: must be >= 1")
    if args.seed < 0:
        raise UsageError(f"--seed = {args.seed}: must be >= 0")
    try:
        base = dict(parse_assignment(a) for a in args.assignments)
        varies = [parse_vary(v) for v in args.vary]
        keys = [k for k, _ in varies]
        if len(set(keys)) != len(keys):
            raise ValueError(f"--vary: a key is varied twice: {keys}")
        clash = set(keys) & set(base)
        if clash:
            raise ValueError(f"--vary and --set both give {sorted(clash)[0]!r}")
        specs, points = [], []
        for p_index, combo in enumerate(itertools.product(*[vals for _, vals in varies])):
            point = dict(zip(keys, combo))
            rig, params = build(args.rig, {**base, **{k: f"{v:.12g}" for k, v in point.items()}})
            points.append(point)
            for r in range(args.repeats):
                specs.append(RunSpec(rig=rig.name, setup=rig.setup(), params=params.as_dict(),
                                     seed=args.seed + r, point=p_index))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    out = Path(args.out or f"beancal-sweep-{args.rig}.csv")
    cache = RunCache(args.cache or out.parent / ".beancal-cache")
    result = run_sweep(specs, cache=cache, out_csv=out, jobs=args.jobs, scheduler=args.scheduler,
                       progress=not args.no_progress)
    summary = _sweep_summary(args.rig, points, result)
    summary.update(out=str(out), runs=len(specs), computed=result.computed, cached=result.cached,
                   failed=result.failed, failure_reasons=result.failure_reasons(), version=package_version())
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(_format_sweep(summary))
    return 0 if result.failed < len(specs) else 1


def _sweep_summary(rig_name, points, result) -> dict:
    observables = RIGS[rig_name].observables
    per_point = []
    for p_index, point in enumerate(points):
        obs = [o for s, o in zip(result.specs, result.observations) if s.point == p_index]
        ok = [o for o in obs if o["status"] == "ok"]
        entry = {"point": p_index, "values": point, "ok": len(ok), "failed": len(obs) - len(ok)}
        for name in observables:
            v = np.array([o["values"][name] for o in ok], float)
            entry[name] = {"mean": float(v.mean()) if len(v) else None,
                           "std": float(v.std(ddof=1)) if len(v) > 1 else None}
        per_point.append(entry)
    return {"rig": rig_name, "points": per_point}


def _format_sweep(summary) -> str:
    lines = [f"{summary['rig']} sweep: {summary['runs']} runs ({summary['computed']} computed, "
             f"{summary['cached']} from cache, {summary['failed']} failed) -> {summary['out']}"]
    observables = RIGS[summary["rig"]].observables
    keys = list(summary["points"][0]["values"]) if summary["points"] else []
    header = "  ".join([f"{k:>26}" for k in keys] + [f"{'ok/failed':>9}"] + [f"{n + ' mean ± sd':>30}" for n in observables])
    lines += [header, "-" * len(header)]
    for p in summary["points"]:
        cells = [f"{p['values'][k]:>26.6g}" for k in keys] + [f"{p['ok']:>4}/{p['failed']:<4}"]
        for n in observables:
            m, s = p[n]["mean"], p[n]["std"]
            cells.append(f"{m:>19.4f} ± {s:<8.4f}" if m is not None and s is not None
                         else f"{(f'{m:.4f}' if m is not None else '-'):>30}")
        lines.append("  ".join(cells))
    for reason, count in summary["failure_reasons"].items():
        lines.append(f"failed x{count}: {reason}")
    return "\n".join(lines)


def cmd_calibrate_steel(args) -> int:
    from pathlib import Path
    from calibration.experiment import load_experiment
    from calibration.figures import calibration_curve_figure
    from calibration.single_factor import calibrate_steel
    from calibration.sweep import RunCache, write_atomically
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs = {args.jobs}: must be >= 1")
    try:
        from calibration.workflow import load_effect_modules, parse_effect
        load_effect_modules(args.effect_module)
        effect_values = None
        if args.with_effect:
            from beans.effects import REGISTRY
            name, values = parse_effect(args.with_effect)
            cls = REGISTRY.get(name)
            effect_values = {f"effects.{name}.{k}": values.get(k, p.default) for k, p in cls.parameters.items()}
        data = load_experiment(args.experiment)
        out = Path(args.out)
        result = calibrate_steel(data, cache=RunCache(out / "cache"), out_dir=out, jobs=args.jobs,
                                 scheduler=args.scheduler, progress=not args.no_progress,
                                 effect_values=effect_values)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    result["experiment"] = args.experiment or "embedded paper data (assets/paper.toml)"
    result["version"] = package_version()
    figures = []
    for step in result["steps"]:
        figures.append(str(calibration_curve_figure(step, out / f"curve-{step['param']}.png")))
    result["figures"] = figures
    write_atomically(out / "steel-calibration.json", json.dumps(result, indent=2))
    if args.json:
        print(json.dumps({"params": result["params"], "steps": [_public_step(s) for s in result["steps"]],
                          "version": result["version"], "out": str(out)}, indent=2))
    else:
        print(_format_steel(result, out))
    return 0 if all(s["status"] == "ok" for s in result["steps"]) else 1


def _public_step(step: dict) -> dict:
    keys = ("param", "value", "r2", "measured", "verification_mean", "verification_std", "relative_error",
            "status", "message", "range", "curve")
    return {k: step[k] for k in keys}


def _format_steel(result: dict, out) -> str:
    lines = [f"bean-steel single-factor calibration ({result['experiment']}, beancal {result['version']})", ""]
    head = (f"{'parameter':28} {'range':>11} {'fitted curve (R²)':>44} {'value':>7} {'verification':>18} "
            f"{'error':>6}   {'paper: value / error':>20}")
    lines += [head, "-" * len(head)]
    for s in result["steps"]:
        a, b, c = s["curve"]
        curve = f"{a:.4g}x² {b:+.4g}x {c:+.4g} ({s['r2']:.4f})"
        value = f"{s['value']:.4f}" if s["value"] is not None else "  -   "
        ver = f"{s['verification_mean']:.2f} ± {s['verification_std']:.2f}"
        paper = f"{s['paper']['value']:g} / {100 * s['paper']['relative_error']:.1f} %"
        lines.append(f"{s['param']:28} {s['range'][0]:>5g}-{s['range'][1]:<5g} {curve:>44} {value:>7} {ver:>18} "
                     f"{100 * s['relative_error']:>5.1f}%   {paper:>20}")
        lines.append(f"{'':28} measured {s['observable']} = {s['measured']:g}")
        if s["status"] != "ok":
            lines.append(f"{'':28} NOT CALIBRATED ({s['status']}): {s['message']}; used {s['value_used']:.4g}")
    lines += ["", f"result: {out / 'steel-calibration.json'}; curves: {', '.join(result['figures'])}"]
    return "\n".join(lines)


def cmd_rsm_fit(args) -> int:
    from calibration.rsm_cli import format_fit, rsm_fit, to_json
    try:
        result = rsm_fit(args.table, [f.strip() for f in args.factors.split(",") if f.strip()], args.response,
                         args.plots)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    print(to_json(result) if args.json else format_fit(result))
    return 0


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
    if args.jobs < 1:
        raise UsageError(f"--jobs = {args.jobs}: must be >= 1")
    for option in ("image", "heap"):
        if getattr(args, option) and rig.name != "repose":
            raise UsageError(f"--{option} applies to the repose rig only")
    seeds = list(range(args.seed, args.seed + args.repeats))
    if args.jobs == 1:
        observations = [rig.run(params, seed=s) for s in seeds]
    else:
        import tempfile
        from rigs.contract import Observation
        from calibration.sweep import RunCache, grid_specs, run_sweep
        with tempfile.TemporaryDirectory() as tmp:
            result = run_sweep(grid_specs(rig, params, [{}], args.repeats, first_seed=args.seed),
                               cache=RunCache(tmp), jobs=args.jobs, progress=False)
        observations = [Observation(**o) for o in result.observations]
    if args.image:
        _save_repose_image(observations, args.image)
    if args.heap:
        _save_heap(observations, args.heap)
    for o in observations:
        o.metadata.pop("side_image_png_b64", None)
        o.metadata.pop("heap", None)
    summary = summarise(rig, params, seeds, observations)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_table(summary))
    return 0 if any(o.ok for o in observations) else 1


def _save_repose_image(observations, path) -> None:
    import base64
    import cv2
    from rigs.image import measure_repose_angle
    first = next((o for o in observations if o.ok and o.metadata.get("side_image_png_b64")), None)
    if first is None:
        print("beancal: no successful repose run to draw", file=sys.stderr)
        return
    png = np.frombuffer(base64.b64decode(first.metadata["side_image_png_b64"]), np.uint8)
    measure_repose_angle(cv2.imdecode(png, cv2.IMREAD_COLOR), annotate=path)


def _save_heap(observations, path) -> None:
    from calibration.sweep import rows_to_csv, write_atomically
    first = next((o for o in observations if o.ok and o.metadata.get("heap")), None)
    if first is None:
        print("beancal: no successful repose run to save", file=sys.stderr)
        return
    heap = first.metadata["heap"]
    rows = [{"bean": i, "x_mm": p[0], "y_mm": p[1], "z_mm": p[2], "qx": q[0], "qy": q[1], "qz": q[2], "qw": q[3]}
            for i, (p, q) in enumerate(zip(heap["positions_mm"], heap["orientations_xyzw"]))]
    write_atomically(path, rows_to_csv(rows))


def cmd_repose_image(args) -> int:
    from rigs.image import measure_repose_angle, read_image
    try:
        result = measure_repose_angle(read_image(args.photo), annotate=args.annotate)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.json:
        print(json.dumps({"repose_deg": result["repose_deg"], "flanks_deg": result["flanks_deg"],
                          "height_px": result["height_px"], "base_px": result["base_px"],
                          "version": package_version()}, indent=2))
    else:
        left, right = result["flanks_deg"]
        print(f"angle of repose {result['repose_deg']:.2f} deg (left flank {left:.2f}, right flank {right:.2f}; "
              f"heap {result['height_px']:.0f} px high, {result['base_px']:.0f} px wide)")
        if args.annotate:
            print(f"annotated image: {args.annotate}")
    return 0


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
        "wall_s": [o.metadata.get("wall_s") for o in observations],
        **({"phases": [o.metadata.get("phases") for o in observations]}
           if any("phases" in o.metadata for o in observations) else {}),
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
    for seed, phases in zip(summary["seeds"], summary.get("phases", [])):
        if phases:
            lines.append(f"seed {seed} phases (simulated / wall s): " + ", ".join(
                f"{name} {p['simulated_s']:.2f} / {p['wall_s']:.1f}" for name, p in phases.items()))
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
