"""`beancal effects`, `beancal fake-lab`, `beancal compare` and `beancal diagnose`: find where the model fails and why."""
from __future__ import annotations

import argparse

from calibration.bench_tests import default_lab_noise
from calibration.data.params import filled_sentence, params_source
from calibration.cli.common import (
    EFFECT_MODULE_HELP,
    add_json_option,
    add_run_options,
    check_positive,
    check_repeats,
    input_errors,
    output_dir,
    output_file,
    print_json,
    runner_from,
)
from calibration.stats.rules import IMPLAUSIBILITY_CUTOFF
from rigs.contract import package_version


def _common() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--effect-module", action="append", default=[], metavar="FILE.py",
                        help=EFFECT_MODULE_HELP)
    common.add_argument("--set", dest="assignments", action="append", default=[], metavar="KEY=VALUE",
                        help="a setup key for every rig that has it, e.g. bean.n_spheres=1 or time_step_s=2.5e-4")
    add_run_options(common)
    return common


def add_parsers(sub) -> None:
    eff = sub.add_parser("effects", help="list the physics effects a model can add",
                         description="The catalogue of effects: parameters with units, bounds and defaults, "
                                     "the physics and its signature in the bench tests, a reference.")
    eff.add_argument("--effect-module", action="append", default=[], metavar="FILE.py",
                     help=EFFECT_MODULE_HELP)
    add_json_option(eff, "the catalogue")
    eff.set_defaults(handler=cmd_effects)
    common = _common()

    lab = sub.add_parser("fake-lab", parents=[common], help="synthetic measurements with a hidden effect",
                         description="Simulate bench measurements with a hidden effect (or none) and bench-like "
                                     "noise: log-normal factors for heights and distances, Gaussian for angles. "
                                     "Nothing in the output names the effect.")
    lab.add_argument("--params", required=True, metavar="PARAMS.json", help="base parameters (calibration result or flat dotted keys)")
    lab.add_argument("--effect", required=True, metavar="NAME[:KEY=VALUE,...]", help="the hidden effect, or none")
    lab.add_argument("--conditions", required=True, metavar="FILE.csv", help="CSV: a rig column and condition columns")
    lab.add_argument("--repeats", type=int, default=10, help="replicates per condition (default 10)")
    lab.add_argument("--noise", default=None, metavar="OBS=S,...",
                     help="noise per reading: a log-sd for the log-scale ones (heights, distances, densities, "
                          "rates, times), an sd in the reading's unit otherwise (deg for angles); default each "
                          "rig's bench-test entry: "
                          + ",".join(f"{k}={v:g}" for k, v in default_lab_noise().items()).replace("%", "%%"))
    lab.add_argument("--seed", type=int, default=0, help="seed of the lab (default 0)")
    lab.add_argument("--out", required=True, metavar="MEAS.csv")
    lab.set_defaults(handler=cmd_fake_lab)

    cmp_ = sub.add_parser("compare", parents=[common], help="compare the model with measurements",
                          description="Simulate every measured condition and report, per condition, rig and "
                                      f"overall, where the model fails (implausibility > {IMPLAUSIBILITY_CUTOFF:g}, trends of residuals).")
    cmp_.add_argument("measurements", metavar="MEAS.csv")
    cmp_.add_argument("--params", required=True, metavar="PARAMS.json")
    cmp_.add_argument("--with-effect", default=None, metavar="NAME[:KEY=VALUE,...]",
                      help="also simulate with this effect (recalibrated on the data when its strength is not given)")
    cmp_.add_argument("--repeats", type=int, default=10, help="simulated seeds per condition (default 10)")
    cmp_.add_argument("--report", default=None, metavar="DIR", help="write compare.json, compare.md and figures here")
    add_json_option(cmp_)
    cmp_.set_defaults(handler=cmd_compare)

    dia = sub.add_parser("diagnose", parents=[common], help="which missing physical effect explains the misfit",
                         description="Recalibrate the base model and each candidate effect on the data (GP emulators "
                                     "per condition), predict held-out conditions, rank by held-out error with "
                                     "delta-BIC and a boundary likelihood-ratio p-value, and give a verdict.")
    dia.add_argument("measurements", metavar="MEAS.csv")
    dia.add_argument("--params", required=True, metavar="PARAMS.json")
    dia.add_argument("--effects", default=None, metavar="NAME,...",
                     help="candidates, comma-separated (default: the catalogue's default candidates; `beancal "
                          "effects` marks the opt-in ones, e.g. cohesion_between_beans)")
    dia.add_argument("--repeats", type=int, default=2, help="seeds per emulator design point to start with (default 2)")
    dia.add_argument("--max-repeats", type=int, default=None, metavar="N",
                     help="run budget: seeds a design point may get while the emulated mean is less sure than a "
                          "third of the measurement's standard error (default 8)")
    dia.add_argument("--grid", type=int, default=4, help="design points per parameter axis (default 4)")
    dia.add_argument("--seed", type=int, default=0)
    dia.add_argument("--report", default=None, metavar="DIR", help="write diagnose.json, diagnose.md and a figure here")
    add_json_option(dia)
    dia.set_defaults(handler=cmd_diagnose)


def _prepare(args):
    """The runner, the user's effect modules and the --set overrides (the input every lab command shares)."""
    from calibration.data.params import load_effect_modules
    from calibration.data.setups import parse_setup_overrides
    runner = runner_from(args)
    with input_errors():
        load_effect_modules(args.effect_module)
        overrides = parse_setup_overrides(args.assignments)
    return runner, overrides


def cmd_effects(args) -> int:
    from beans.effects import REGISTRY
    from calibration.data.params import load_effect_modules
    from calibration.diagnosis.render import format_effects
    with input_errors():
        load_effect_modules(args.effect_module)
    catalogue = [REGISTRY.get(n).describe() for n in REGISTRY.names()]
    print_json({"effects": catalogue, "version": package_version()}) if args.json else print(format_effects(catalogue))
    return 0


def _say_filled(source: dict) -> None:
    """The first line of a command whose params file lacks keys its tests use (data.params: the one rule)."""
    sentence = filled_sentence(source)
    if sentence:
        print(sentence)


def cmd_fake_lab(args) -> int:
    from calibration.data import load_conditions, load_params, parse_effect, with_effect
    from calibration.diagnosis import fake_lab, parse_noise
    runner, overrides = _prepare(args)
    check_repeats(args.repeats)
    with input_errors():
        params = load_params(args.params)
        if args.effect.strip().lower() != "none":
            params = with_effect(params, *parse_effect(args.effect))
        conditions = load_conditions(args.conditions)
        noise = parse_noise(args.noise)
        _say_filled(params_source(args.params, {c.rig for c in conditions}))
    output_file(args.out, "--out", (".csv",))
    lab = fake_lab(params, conditions, runner, repeats=args.repeats, noise=noise, seed=args.seed,
                   setup_overrides=overrides)
    lab.save(args.out)
    rows, failed = lab.rows(), lab.failed_runs
    print(f"wrote {len(rows)} measurements of {len(conditions)} conditions to {args.out}"
          + (f" ({failed} failed runs left out)" if failed else ""))
    return 0


def cmd_compare(args) -> int:
    from calibration.data import load_measurements, load_params, parse_effect
    from calibration.diagnosis import compare
    from calibration.diagnosis.render import compare_text
    runner, overrides = _prepare(args)
    check_repeats(args.repeats, 2)
    with input_errors():
        meas = load_measurements(args.measurements)
        params = load_params(args.params)
        effect = parse_effect(args.with_effect) if args.with_effect else None
        source = params_source(args.params, {c.rig for c in meas.conditions()})
    if args.report:
        output_dir(args.report, "--report")
    check = compare(meas, params, runner, repeats=args.repeats, effect=effect, setup_overrides=overrides)
    out = check.save(args.report) if args.report else check.to_dict()
    if args.json:
        print_json({**out, "params_source": source})
    else:
        _say_filled(source)
        print(compare_text(out))
    return 0


def cmd_diagnose(args) -> int:
    from calibration.data import load_measurements, load_params
    from calibration.diagnosis import diagnose
    from calibration.diagnosis.render import diagnose_text
    runner, overrides = _prepare(args)
    check_repeats(args.repeats)
    check_positive("--grid", args.grid, 3)
    with input_errors():
        meas = load_measurements(args.measurements)
        params = load_params(args.params)
        candidates = [c.strip() for c in args.effects.split(",")] if args.effects else None
        source = params_source(args.params, {c.rig for c in meas.conditions()})
    if args.report:
        output_dir(args.report, "--report")
    report = diagnose(meas, params, runner, candidates=candidates, repeats=args.repeats, per_axis=args.grid,
                      seed=args.seed, setup_overrides=overrides, max_repeats=args.max_repeats)
    if args.report:
        report.save(args.report)
    if args.json:
        print_json({**report.to_dict(short=True), "params_source": source})
    else:
        _say_filled(source)
        print(diagnose_text(report))
    return 0
