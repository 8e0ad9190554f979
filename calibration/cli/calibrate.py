"""`beancal calibrate steel`, `beancal calibrate bean` and `beancal reproduce`."""
from __future__ import annotations

import sys
from pathlib import Path

from calibration.bean_bean.presets import PRESETS
from calibration.bench_tests import waves_rigs
from calibration.cli.common import (
    EFFECT_MODULE_HELP,
    UsageError,
    add_json_option,
    add_run_options,
    input_errors,
    output_dir,
    print_json,
    runner_from,
)
from calibration.data.keyvalue import parse_pairs
from calibration.data.params import load_steel

# What `--json` prints of a waves calibration (alone, or under "bean" in reproduce).
WAVES_JSON_KEYS = ("method", "params", "set", "verification", "waves", "runs", "wall_s", "identifiability")


PRESET_HELP = ("scale of the bean-bean runs: paper (the bench's 1000-bean heaps and protocol; the only calibration), "
               "small-heaps (250 beans: the method's cost at a smaller scale; these heaps stand ~5 deg flatter, so "
               "never an answer), smoke (30 beans: checks that the pipeline runs in about a minute); default paper")


def _add_experiment(parser) -> None:
    parser.add_argument("experiment", nargs="?", default=None, metavar="EXPERIMENT.toml",
                        help="bench measurements (schema of assets/paper.toml); default: the embedded paper data")


def add_parsers(sub, cal_sub) -> None:
    steel = cal_sub.add_parser(
        "steel", help="bean-steel restitution, static and rolling friction (drop, slide, roll tests)",
        description="The paper's single-factor bean-steel calibration: restitution (drop test), then static "
                    "friction (slide test), then rolling friction (roll test); each a 7-level x 10-repeat sweep, a "
                    "quadratic curve, its inverse at the measurement and a 10-repeat verification.")
    _add_experiment(steel)
    steel.add_argument("--out", default="beancal-steel", metavar="DIR",
                       help="output folder for the JSON result, CSVs of every run and PNG curves (default beancal-steel)")
    steel.add_argument("--with-effect", default=None, metavar="NAME[:KEY=VALUE,...]",
                       help="calibrate with this effect active (its parameters as given, defaults otherwise)")
    steel.add_argument("--effect-module", action="append", default=[], metavar="FILE.py",
                       help=EFFECT_MODULE_HELP)
    _add_seed_stream(steel)
    add_run_options(steel)
    add_json_option(steel)
    steel.set_defaults(handler=cmd_calibrate_steel)

    bean = cal_sub.add_parser(
        "bean", help="bean-bean restitution, static and rolling friction (repose test: ascent, CCD, RSM)",
        description="The paper's bean-bean calibration on the repose rig: steepest ascent (Table 2), a rotatable "
                    "CCD around the best step with +-1 = the neighbouring steps, quadratic surfaces of the "
                    "relative error delta (the paper's) and of the angle itself, their optima inside the design, "
                    "and a verification of both. At the bench's scale ('paper' preset: 1000-bean heaps, the paper's "
                    "23-run CCD) this takes hours: 4 h 21 min on 2 cores.")
    _add_experiment(bean)
    bean.add_argument("--steel", metavar="STEEL.json",
                      help="bean-steel values: a `calibrate steel` result or a flat JSON of dotted keys "
                           "(default: the paper's calibrated 0.445 / 0.452 / 0.091)")
    bean.add_argument("--method", choices=("paper", "waves"), default="paper",
                      help="paper: steepest ascent, CCD and response surfaces (the paper's); waves: history "
                           "matching in waves, the set of values the angle does not rule out and a verified point "
                           "in it (default paper)")
    bean.add_argument("--bench-sd", type=float, default=None, metavar="DEG",
                      help="waves: standard error of the bench's mean angle, deg (default: the model's heap "
                           "scatter / sqrt(10), as the paper gives no spread)")
    bean.add_argument("--seed", type=int, default=0, help="waves: seed of the designs (default 0)")
    bean.add_argument("--runs-per-point", action="append", default=None, metavar="RIG=N",
                      help="waves: simulated runs per design point of a matched test, 1-10 (repeatable; default "
                           f"{', '.join(f'{r}={n}' for r, n in waves_rigs().items())}: an aimed bed drop scatters ~15 %%, a heap ~6 %%)")
    bean.add_argument("--measurements", default=None, metavar="M.csv",
                      help="waves: more bean-bean bench tests to match jointly with the angle (the tidy CSV of "
                           f"`fake-lab`/`compare`: rows of rigs {', '.join(waves_rigs())}, any reading the bench "
                           "takes on them; repose rows replace the experiment's angle); each test's standard error is "
                           "its replicates'")
    bean.add_argument("--preset", choices=sorted(PRESETS), default="paper", help=PRESET_HELP)
    bean.add_argument("--beans", type=int, default=None, metavar="N", help="override the preset's beans per heap")
    bean.add_argument("--out", default="beancal-bean", metavar="DIR", help="output folder (default beancal-bean)")
    add_run_options(bean)
    add_json_option(bean, "params and verification")
    bean.set_defaults(handler=cmd_calibrate_bean)


def add_reproduce_parser(sub) -> None:
    from calibration.reproduce.reproduce import DEFAULT_CHECK_HEAPS, FULL_SCALE_WALL, MAX_CHECK_HEAPS
    rep = sub.add_parser(
        "reproduce", help="the paper's whole method end to end, with a side-by-side report",
        description="The bean-steel calibration (drop, slide, roll: single factor, verifications with their 95 % "
                    "CI), the reanalysis of the paper's own Table 4 (eq. (13) and Table 5 recomputed, its errata "
                    "flagged) and the paper's bean-bean values checked at full scale on 1000-bean heaps (~13 min on "
                    "2 cores); or, with --method paper|waves, a bean-bean calibration at full scale (hours). Writes a "
                    "report folder: reproduce.json, CSVs of every run, PNG figures and report.md with the paper / "
                    "ours / difference table. Resumable: finished runs are kept in the run cache.")
    _add_experiment(rep)
    rep.add_argument("--method", choices=("check", "paper", "waves"), default="check",
                     help=f"the bean-bean half: check (the paper's values on {DEFAULT_CHECK_HEAPS} full-scale heaps, "
                          f"their mean and 95 %% CI against the bench; ~11 min on 2 cores), paper (the paper's "
                          f"steepest ascent, CCD and surfaces: {FULL_SCALE_WALL['paper']}) or waves (history "
                          f"matching: {FULL_SCALE_WALL['waves']}); default check")
    rep.add_argument("--preset", choices=sorted(PRESETS), default="paper",
                     help=PRESET_HELP.replace("bean-bean runs", "bean-bean calibration's runs (--method paper|waves; "
                                              "the check always runs the bench's heaps)"))
    rep.add_argument("--out", default="beancal-reproduce", metavar="DIR", help="report folder (default beancal-reproduce)")
    rep.add_argument("--bean-bean-check", type=int, default=None, metavar="HEAPS",
                     help=f"heaps of the bench's 1000 beans at the paper's bean-bean values (~5.5 min a heap on one "
                          f"core), 1-{MAX_CHECK_HEAPS}; default {DEFAULT_CHECK_HEAPS} with --method check, 0 (none) "
                          "with the calibrations")
    _add_seed_stream(rep)
    add_run_options(rep)
    add_json_option(rep, "params and verification")
    rep.set_defaults(handler=cmd_reproduce)


def _add_seed_stream(parser) -> None:
    from calibration.data.limits import MAX_SEED_STREAM
    parser.add_argument("--seed-stream", type=int, default=0, metavar="N",
                        help=f"which disjoint block of seeds the bean-steel runs take, 0-{MAX_SEED_STREAM} (default 0): "
                             "the same calibration on another stream shows how far its answer moves with the seeds")


def cmd_calibrate_steel(args) -> int:
    from calibration.data.experiment import Experiment
    from calibration.data.params import effect_values as full_effect_values
    from calibration.data.params import load_effect_modules, parse_effect
    from calibration.paper.render_steel import format_steel
    from calibration.paper.steel import calibrate_steel
    from calibration.paper.steel_plan import paper_steps
    from calibration.paper.steel_step import check_seed_stream
    runner = runner_from(args)
    with input_errors():
        check_seed_stream(args.seed_stream, "--seed-stream")
        load_effect_modules(args.effect_module)
        effect_values = None
        if args.with_effect:
            effect_values = full_effect_values(*parse_effect(args.with_effect))
        experiment = Experiment.load(args.experiment)
        paper_steps(experiment)  # every bench value the steps need, checked before any run
    out = output_dir(args.out, "--out")
    result = calibrate_steel(experiment, runner, out_dir=out, effect_values=effect_values,
                             seed_stream=args.seed_stream)
    public = result.save(out)
    if args.json:
        print_json({"params": public["params"], "steps": [_public_step(s) for s in public["steps"]],
                    "sequential": public["sequential"], "consistent": public["consistent"],
                    "warnings": public["warnings"], "seed_stream": public["seed_stream"],
                    "version": public["version"], "out": str(out)})
    else:
        print(format_steel(public, out))
    return 0 if result.ok else 1


def _public_step(step: dict) -> dict:
    keys = ("param", "value", "ci95", "interval", "r2", "measured", "verification_mean", "verification_std",
            "relative_error", "verification", "verdict", "reason", "status", "message", "range", "curve", "rounds")
    return {k: step[k] for k in keys}


def cmd_calibrate_bean(args) -> int:
    from calibration.data.experiment import Experiment
    from calibration.paper.bean import calibrate_bean
    from calibration.paper.render import format_bean
    runner = runner_from(args)
    with input_errors():
        steel = load_steel(args.steel)
    overrides = {}
    if args.beans is not None:
        if not 10 <= args.beans <= 5000:
            raise UsageError(f"--beans = {args.beans}: must be an integer in [10, 5000]")
        overrides["repose"] = {"n_seeds": args.beans}
    with input_errors():
        experiment = Experiment.load(args.experiment)
        experiment.check(("bench.repose.repose_deg",))
    out = output_dir(args.out, "--out")
    if args.method == "waves":
        return _calibrate_bean_waves(args, experiment, steel, runner, out, overrides)
    if args.measurements:
        raise UsageError("--measurements: only with --method waves (the paper's method matches the angle alone)")
    result = calibrate_bean(experiment, steel, runner, preset=args.preset, out_dir=out, overrides=overrides)
    public = result.save(out, experiment.source)
    if args.json:
        print_json({"params": public["params"], "verification": public["verification"],
                    "best_step": public["best_step"], "notes": public["notes"], "version": public["version"],
                    "out": str(out)})
    else:
        print(format_bean(public, out))
    return 0


def _calibrate_bean_waves(args, experiment, steel, runner, out, overrides) -> int:
    from calibration.waves.calibrate import calibrate_bean_waves
    from calibration.waves.render import format_waves
    if args.bench_sd is not None and not 0 < args.bench_sd < 20:
        raise UsageError(f"--bench-sd = {args.bench_sd}: must be a positive number of degrees below 20")
    if args.seed < 0:
        raise UsageError(f"--seed = {args.seed}: must be an integer >= 0")
    if args.runs_per_point:
        overrides["runs_per_point"] = _runs_per_point(args.runs_per_point)
    measurements = None
    if args.measurements:
        from calibration.data.measurements import load_measurements
        with input_errors():
            measurements = load_measurements(args.measurements)
    # Bad measurements (a rig without bean-bean contacts, ...) raise InputError before any run: exit 2.
    result = calibrate_bean_waves(experiment, steel, runner, preset=args.preset, out_dir=out, overrides=overrides,
                                  seed=args.seed, bench_sd_deg=args.bench_sd, measurements=measurements)
    public = result.save(out, experiment.source)
    if args.json:
        print_json({**{k: public[k] for k in WAVES_JSON_KEYS}, "version": public["version"], "out": str(out)})
    else:
        print(format_waves(public, out))
    return 0


def _runs_per_point(items: list[str]) -> dict[str, int]:
    """--runs-per-point RIG=N (repeatable) -> {rig: n}; the rig names and ranges are checked by the waves."""
    def whole(raw: str) -> int:
        if not raw.isdigit():
            raise ValueError
        return int(raw)

    return parse_pairs(items, what="--runs-per-point", value=whole, value_text="a whole number", form="RIG=N",
                       example="bed_drop=4")


def cmd_reproduce(args) -> int:
    from calibration.data.experiment import Experiment
    from calibration.paper.steel_plan import paper_steps
    from calibration.paper.steel_step import check_seed_stream
    from calibration.reproduce.render import format_summary
    from calibration.reproduce.reproduce import MAX_CHECK_HEAPS, reproduce
    runner = runner_from(args)
    with input_errors():
        check_seed_stream(args.seed_stream, "--seed-stream")
        experiment = Experiment.load(args.experiment)
        paper_steps(experiment)
        experiment.check(("bench.repose.repose_deg",))
    low = 1 if args.method == "check" else 0
    if args.bean_bean_check is not None and not low <= args.bean_bean_check <= MAX_CHECK_HEAPS:
        raise UsageError(f"--bean-bean-check = {args.bean_bean_check}: must be a number of heaps in {low}-"
                         f"{MAX_CHECK_HEAPS}" + (" with --method check (the check is its bean-bean half)" if low else ""))
    result = reproduce(experiment, runner, out=output_dir(args.out, "--out"), preset=args.preset,
                       method=args.method, bean_bean_check=args.bean_bean_check,
                       seed_stream=args.seed_stream).to_dict()
    if args.json:
        extra = {}
        if result["method"] == "waves":
            extra["bean"] = {k: result["bean"][k] for k in WAVES_JSON_KEYS}
        print_json({"method": result["method"], "params": result["params"], "params_source": result["params_source"],
                    "verification": result["verification"], "warnings": result["warnings"],
                    **extra, **({"bean_bean_check": result["bean_bean_check"]} if "bean_bean_check" in result else {}),
                    "version": result["version"], "report": str(Path(args.out) / "report.md")})
    else:
        print(format_summary(result))
    print(f"report: {Path(args.out) / 'report.md'}", file=sys.stderr)
    return 0
