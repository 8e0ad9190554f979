"""CLI commands `beancal calibrate bean` and `beancal reproduce` (registered by calibration.cli)."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from calibration.bean_bean import FACTORS, PRESETS
from rigs.contract import package_version


def _add_experiment(parser) -> None:
    parser.add_argument("experiment", nargs="?", default=None, metavar="EXPERIMENT.toml",
                        help="bench measurements (schema of assets/paper.toml); default: the embedded paper data")


def _add_run_options(parser) -> None:
    """Options every long calibration command shares: where the runs go and how the answer is printed."""
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="send the runs to a dask.distributed cluster")
    parser.add_argument("--json", action="store_true", help="print params and verification as JSON")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def add_parsers(sub, cal_sub, usage_error) -> None:
    bean = cal_sub.add_parser(
        "bean", help="bean-bean restitution, static and rolling friction (repose test: ascent, CCD, RSM)",
        description="The paper's bean-bean calibration on the repose rig: steepest ascent (Table 2), a rotatable "
                    "CCD around the best step with +-1 = the neighbouring steps, quadratic surfaces of the "
                    "relative error delta (the paper's) and of the angle itself, their optima inside the design, "
                    "and a verification of both. Presets: 'fast' (250 beans, fewer repeats; ~14 min here) and "
                    "'paper' (1000 beans, the paper's 23-run CCD; hours).")
    _add_experiment(bean)
    bean.add_argument("--steel", metavar="STEEL.json",
                      help="bean-steel values: a `calibrate steel` result or a flat JSON of dotted keys "
                           "(default: the paper's calibrated 0.445 / 0.452 / 0.091)")
    bean.add_argument("--preset", choices=sorted(PRESETS), default="fast", help="scale of the runs (default fast)")
    bean.add_argument("--beans", type=int, default=None, metavar="N", help="override the preset's beans per heap")
    bean.add_argument("--out", default="beancal-bean", metavar="DIR", help="output folder (default beancal-bean)")
    _add_run_options(bean)
    bean.set_defaults(handler=lambda args: cmd_calibrate_bean(args, usage_error))

    rep = sub.add_parser(
        "reproduce", help="the paper's whole method end to end, with a side-by-side report",
        description="Steel calibration (drop, slide, roll) then bean-bean calibration (repose) on the embedded paper "
                    "data or an experiment file; writes a report folder: reproduce.json, CSVs of every run, PNG "
                    "figures and report.md with the paper / ours / difference table and a check of the paper's own "
                    "derived numbers. Resumable: finished runs are cached in OUT/cache.")
    _add_experiment(rep)
    rep.add_argument("--preset", choices=sorted(PRESETS), default="fast",
                     help="fast: 250-bean heaps, fewer repeats (~14 min here); paper: full scale (hours)")
    rep.add_argument("--out", default="beancal-reproduce", metavar="DIR", help="report folder (default beancal-reproduce)")
    _add_run_options(rep)
    rep.set_defaults(handler=lambda args: cmd_reproduce(args, usage_error))


def _load_steel(path, usage_error) -> dict:
    from calibration.paper import paper_params
    if path is None:
        return {k: v for k, v in paper_params().as_dict().items() if k.startswith("bean_steel.")}
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise usage_error(f"--steel {path!r}: cannot read JSON ({exc})") from None
    params = data.get("params", data) if isinstance(data, dict) else None
    keys = ("bean_steel.restitution", "bean_steel.static_friction", "bean_steel.rolling_friction")
    if not isinstance(params, dict) or any(k not in params for k in keys):
        raise usage_error(f"--steel {path!r}: needs the keys {', '.join(keys)} (at top level or under 'params')")
    return {k: float(v) for k, v in params.items() if k.startswith("bean_steel.") or k.startswith("effects.")}


def cmd_calibrate_bean(args, usage_error) -> int:
    from calibration.bean_bean import calibrate_bean
    from calibration.experiment import load_experiment
    from calibration.reproduce import bean_figures, public_bean_result
    from calibration.sweep import RunCache, write_atomically
    if args.jobs is not None and args.jobs < 1:
        raise usage_error(f"--jobs = {args.jobs}: must be >= 1")
    steel = _load_steel(args.steel, usage_error)
    overrides = {}
    if args.beans is not None:
        if not 10 <= args.beans <= 5000:
            raise usage_error(f"--beans = {args.beans}: must be an integer in [10, 5000]")
        overrides["repose"] = {"n_seeds": args.beans}
    out = Path(args.out)
    try:
        data = load_experiment(args.experiment)
        result = calibrate_bean(data, steel, cache=RunCache(out / "cache"), preset=args.preset, out_dir=out,
                                jobs=args.jobs, scheduler=args.scheduler, progress=not args.no_progress,
                                overrides=overrides)
    except ValueError as exc:
        raise usage_error(str(exc)) from None
    figures = bean_figures(result, out)
    public = public_bean_result(result)
    public.update(version=package_version(), figures=figures,
                  experiment=args.experiment or "embedded paper data (assets/paper.toml)")
    write_atomically(out / "bean-calibration.json", json.dumps(public, indent=2))
    if args.json:
        print(json.dumps({"params": public["params"], "verification": public["verification"],
                          "best_step": public["best_step"], "notes": public["notes"], "version": public["version"],
                          "out": str(out)}, indent=2))
    else:
        print(format_bean(public, out))
    return 0


def format_bean(r: dict, out) -> str:
    lines = [f"bean-bean calibration ({r['preset']} preset, {r['setup']['n_seeds']} beans; bench {r['measured_deg']:g} deg)",
             "", "steepest ascent:", f"  {'step':>4} {'restitution':>11} {'static':>7} {'rolling':>8} {'angle deg':>10} {'delta %':>8}"]
    for a in r["ascent"]:
        p = a["params"]
        lines.append(f"  {a['step']:>4} {p[FACTORS[0]]:>11.3f} {p[FACTORS[1]]:>7.3f} {p[FACTORS[2]]:>8.4f} "
                     f"{a['angle_deg']:>10.2f} {a['delta_pct']:>8.2f}" + ("  <- best" if a["step"] == r["best_step"] else ""))
    for name, f in r["fits"].items():
        lines.append(f"{name} = {f['equation']}  (R² {f['anova']['r2']:.4f})")
    for which, v in r["verification"].items():
        p = v["params"]
        lines.append(f"{which.replace('_', ' ')} optimum: ({p[FACTORS[0]]:.3f}, {p[FACTORS[1]]:.3f}, {p[FACTORS[2]]:.4f}) "
                     f"-> verification {v['mean_deg']:.2f} ± {v['std_deg']:.2f} deg, error {100 * v['relative_error']:.1f} %")
    lines += [f"note: {n}" for n in r["notes"]]
    from calibration.paper import paper_data
    bb = paper_data()["reference"]["bean_bean"]
    lines.append(f"paper: ({bb['restitution']:g}, {bb['static_friction']:g}, {bb['rolling_friction']:g}) -> "
                 f"{bb['simulated_repose_deg']:g} deg, {100 * bb['relative_error']:.2f} %; "
                 f"result: {out / 'bean-calibration.json'}")
    return "\n".join(lines)


def cmd_reproduce(args, usage_error) -> int:
    from calibration.experiment import load_experiment
    from calibration.reproduce import format_summary, reproduce
    if args.jobs is not None and args.jobs < 1:
        raise usage_error(f"--jobs = {args.jobs}: must be >= 1")
    try:
        data = load_experiment(args.experiment)
        result = reproduce(data, out=Path(args.out), preset=args.preset, jobs=args.jobs, scheduler=args.scheduler,
                           progress=not args.no_progress,
                           experiment_label=args.experiment or "embedded paper data (assets/paper.toml)")
    except ValueError as exc:
        raise usage_error(str(exc)) from None
    if args.json:
        print(json.dumps({"params": result["params"], "verification": result["verification"],
                          "version": result["version"], "report": str(Path(args.out) / "report.md")}, indent=2))
    else:
        print(format_summary(result))
    print(f"report: {Path(args.out) / 'report.md'}", file=sys.stderr)
    return 0
