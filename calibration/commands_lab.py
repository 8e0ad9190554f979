"""The `effects`, `fake-lab`, `compare` and `diagnose` commands: find where the model fails and why."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from rigs.contract import package_version


def add_parsers(sub, usage_error, keys_epilog):
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--effect-module", action="append", default=[], metavar="FILE.py",
                        help="load user-defined effects from a Python file (repeatable)")
    common.add_argument("--set", dest="assignments", action="append", default=[], metavar="KEY=VALUE",
                        help="a setup key for every rig that has it, e.g. bean.n_spheres=1 or time_step_s=2.5e-4")
    common.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    common.add_argument("--cache", default=None, metavar="DIR", help="run cache (default .beancal-cache)")
    common.add_argument("--no-progress", action="store_true", help="no progress bars")

    eff = sub.add_parser("effects", parents=[common], help="list the physics effects a model can add",
                         description="The catalogue of effects: parameters with units, bounds and defaults, "
                                     "the physics and its signature in the bench tests, a reference.")
    eff.add_argument("--json", action="store_true")
    eff.set_defaults(handler=lambda a: cmd_effects(a, usage_error))

    lab = sub.add_parser("fake-lab", parents=[common], help="synthetic measurements with a hidden effect",
                         description="Simulate bench measurements with a hidden effect (or none) and bench-like "
                                     "noise: log-normal factors for heights and distances, Gaussian for angles. "
                                     "Nothing in the output names the effect.")
    lab.add_argument("--params", required=True, metavar="PARAMS.json", help="base parameters (calibration result or flat dotted keys)")
    lab.add_argument("--effect", required=True, metavar="NAME[:KEY=VALUE,...]", help="the hidden effect, or none")
    lab.add_argument("--conditions", required=True, metavar="FILE.csv", help="CSV: a rig column and condition columns")
    lab.add_argument("--repeats", type=int, default=10, help="replicates per condition (default 10)")
    lab.add_argument("--noise", default=None, metavar="OBS=S,...",
                     help="noise: log-sd for rebound_mm, roll_distance_mm; sd in deg for angles "
                          "(default rebound_mm=0.10,roll_distance_mm=0.05,slide_angle_deg=0.5,repose_deg=0.5)")
    lab.add_argument("--seed", type=int, default=0, help="seed of the lab (default 0)")
    lab.add_argument("--out", required=True, metavar="MEAS.csv")
    lab.set_defaults(handler=lambda a: cmd_fake_lab(a, usage_error))

    cmp_ = sub.add_parser("compare", parents=[common], help="compare the model with measurements",
                          description="Simulate every measured condition and report, per condition, rig and "
                                      "overall, where the model fails (implausibility > 3, trends of residuals).")
    cmp_.add_argument("measurements", metavar="MEAS.csv")
    cmp_.add_argument("--params", required=True, metavar="PARAMS.json")
    cmp_.add_argument("--with-effect", default=None, metavar="NAME[:KEY=VALUE,...]",
                      help="also simulate with this effect (recalibrated on the data when its strength is not given)")
    cmp_.add_argument("--repeats", type=int, default=10, help="simulated seeds per condition (default 10)")
    cmp_.add_argument("--report", default=None, metavar="DIR", help="write compare.json, compare.md and figures here")
    cmp_.add_argument("--json", action="store_true")
    cmp_.set_defaults(handler=lambda a: cmd_compare(a, usage_error))

    dia = sub.add_parser("diagnose", parents=[common], help="which missing physical effect explains the misfit",
                         description="Recalibrate the base model and each candidate effect on the data (GP emulators "
                                     "per condition), predict held-out conditions, rank by held-out error with "
                                     "delta-BIC and a boundary likelihood-ratio p-value, and give a verdict.")
    dia.add_argument("measurements", metavar="MEAS.csv")
    dia.add_argument("--params", required=True, metavar="PARAMS.json")
    dia.add_argument("--effects", default=None, metavar="NAME,...", help="candidates (default: every known effect)")
    dia.add_argument("--repeats", type=int, default=2, help="seeds per emulator design point (default 2)")
    dia.add_argument("--grid", type=int, default=4, help="design points per parameter axis (default 4)")
    dia.add_argument("--seed", type=int, default=0)
    dia.add_argument("--report", default=None, metavar="DIR", help="write diagnose.json, diagnose.md and a figure here")
    dia.add_argument("--json", action="store_true")
    dia.set_defaults(handler=lambda a: cmd_diagnose(a, usage_error))


def _setup_overrides(assignments):
    from calibration.measurements import condition_columns
    from calibration.settings import parse_assignment
    from rigs import RIGS
    out = {}
    for text in assignments:
        key, raw = parse_assignment(text)
        kinds = [condition_columns(r)[key] for r in RIGS if key in condition_columns(r)]
        if not kinds:
            raise ValueError(f"--set {key!r}: not a setup key of any rig")
        kind = kinds[0]
        try:
            out[key] = (raw.lower() in ("true", "1")) if kind is bool else kind(raw)
        except ValueError:
            raise ValueError(f"--set {key} = {raw!r}: must be {'an integer' if kind is int else 'a number'}") from None
    return out


def _prepare(args, usage_error):
    from calibration.sweep import RunCache
    from calibration.workflow import load_effect_modules
    if args.jobs is not None and args.jobs < 1:
        raise usage_error(f"--jobs = {args.jobs}: must be >= 1")
    try:
        load_effect_modules(args.effect_module)
        overrides = _setup_overrides(args.assignments)
    except ValueError as exc:
        raise usage_error(str(exc)) from None
    return overrides, RunCache(args.cache or ".beancal-cache")


def cmd_effects(args, usage_error) -> int:
    from beans.effects import REGISTRY
    _prepare(args, usage_error)
    catalogue = [REGISTRY.get(n).describe() for n in REGISTRY.names()]
    if args.json:
        print(json.dumps({"effects": catalogue, "version": package_version()}, indent=2))
        return 0
    for e in catalogue:
        print(f"{e['name']}: {e['summary']}")
        for key, p in e["parameters"].items():
            print(f"    {p['key']:52s} [{p['low']:g}, {p['high']:g}] {p['unit']}, default {p['default']:g}: {p['help']}")
        print(f"  {e['explanation']}")
        print(f"  reference: {e['reference']}\n")
    return 0


def cmd_fake_lab(args, usage_error) -> int:
    from calibration.fakelab import fake_lab, parse_noise
    from calibration.measurements import load_conditions, write_measurements
    from calibration.workflow import load_params, parse_effect, with_effect
    overrides, cache = _prepare(args, usage_error)
    try:
        params = load_params(args.params)
        if args.effect.strip().lower() != "none":
            name, values = parse_effect(args.effect)
            params = with_effect(params, name, values)
        conditions = load_conditions(args.conditions)
        noise = parse_noise(args.noise)
        if args.repeats < 1:
            raise ValueError(f"--repeats = {args.repeats}: must be >= 1")
        rows, failed = fake_lab(params, conditions, repeats=args.repeats, noise=noise, seed=args.seed, cache=cache,
                                jobs=args.jobs, setup_overrides=overrides, progress=not args.no_progress)
    except ValueError as exc:
        raise usage_error(str(exc)) from None
    write_measurements(rows, args.out)
    print(f"wrote {len(rows)} measurements of {len(conditions)} conditions to {args.out}"
          + (f" ({failed} failed runs left out)" if failed else ""))
    return 0


def _compare_once(meas, params, args, overrides, cache):
    from calibration.compare import compare
    from calibration.simulate import simulate_conditions
    sims = simulate_conditions(meas.conditions(), params, repeats=args.repeats, cache=cache, jobs=args.jobs,
                               setup_overrides=overrides, progress=not args.no_progress)
    return compare(meas, sims)


def cmd_compare(args, usage_error) -> int:
    from calibration.compare import comparison_figures
    from calibration.measurements import load_measurements
    from calibration.sweep import write_atomically
    from calibration.workflow import load_params, parse_effect, with_effect
    overrides, cache = _prepare(args, usage_error)
    try:
        meas = load_measurements(args.measurements)
        params = load_params(args.params)
        effect = parse_effect(args.with_effect) if args.with_effect else None
        if args.repeats < 2:
            raise ValueError(f"--repeats = {args.repeats}: must be >= 2 (a CI needs two)")
    except ValueError as exc:
        raise usage_error(str(exc)) from None
    results = {"base": _compare_once(meas, params, args, overrides, cache)}
    effect_params = None
    if effect:
        from beans.effects import REGISTRY
        name, values = effect
        cls = REGISTRY.get(name)
        if cls.strength in values:
            effect_params = with_effect(params, name, values)
            how = "as given"
        else:
            from calibration.diagnose import Diagnosis, ModelSpec
            d = Diagnosis(meas, params, cache=cache, repeats=2, per_axis=4, jobs=args.jobs, setup_overrides=overrides)
            fixed = {k: p.default for k, p in cls.parameters.items() if k != cls.strength}
            fixed.update(values)
            effect_params = ContactParamsFromDict(d.score(ModelSpec(name, fixed))["params"])
            how = "recalibrated on these measurements"
        results[f"with {name}"] = _compare_once(meas, effect_params, args, overrides, cache)
    out = {"measurements": meas.source, "params": params.as_dict(), "repeats": args.repeats,
           "version": package_version(), **results["base"].as_dict()}
    if effect_params is not None:
        after = results[f"with {effect[0]}"]
        out["with_effect"] = {"effect": effect[0], "how": how, "params": effect_params.as_dict(), **after.as_dict()}
        out["error_before_after"] = _before_after(results["base"], after)
    if args.report:
        report = Path(args.report)
        figs = comparison_figures(results, report)
        if effect_params is not None:
            figs.append(_before_after_figure(out["error_before_after"], report / "error-before-after.png"))
        out["figures"] = [str(f) for f in figs]
        write_atomically(report / "compare.json", json.dumps(out, indent=2, default=_jsonable))
        write_atomically(report / "compare.md", _compare_markdown(out))
    if args.json:
        print(json.dumps(out, indent=2, default=_jsonable))
    else:
        print(_compare_text(out))
    return 0


def ContactParamsFromDict(values):
    from beans import ContactParams
    return ContactParams.from_dict(values)


def _jsonable(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def _before_after(before, after) -> dict:
    rows = []
    for b, a in zip(before.summary["per_rig"], after.summary["per_rig"]):
        rows.append({"rig": b["rig"], "observable": b["observable"], "rms_relative_error_before": b["rms_relative_error"],
                     "rms_relative_error_after": a["rms_relative_error"], "implausible_before": b["implausible"],
                     "implausible_after": a["implausible"]})
    return {"per_rig": rows, "overall_before": before.summary["rms_relative_error"],
            "overall_after": after.summary["rms_relative_error"]}


def _before_after_figure(table, path):
    from calibration.figures import plt, save_atomically
    labels = [f"{r['rig']}\n{r['observable']}" for r in table["per_rig"]] + ["overall"]
    before = [r["rms_relative_error_before"] for r in table["per_rig"]] + [table["overall_before"]]
    after = [r["rms_relative_error_after"] for r in table["per_rig"]] + [table["overall_after"]]
    x = np.arange(len(labels))
    fig, ax = plt.subplots(figsize=(1.8 * len(labels) + 2, 3.5))
    ax.bar(x - 0.2, 100 * np.array(before), 0.4, label="base model")
    ax.bar(x + 0.2, 100 * np.array(after), 0.4, label="with the effect")
    ax.set_xticks(x, labels)
    ax.set_ylabel("RMS relative error, %")
    ax.legend()
    return save_atomically(fig, path)


def _compare_text(out) -> str:
    lines = [f"compare: {out['measurements']} ({len(out['conditions'])} conditions, {out['repeats']} simulated seeds each)",
             f"{'condition':44} {'observable':>16} {'measured (95% CI)':>26} {'simulated (95% CI)':>26} {'z':>7} {'I>3':>4}"]
    for r in out["conditions"]:
        m = f"{r['measured_mean']:.3g} ({r['measured_ci95'][0]:.3g}-{r['measured_ci95'][1]:.3g})"
        s = f"{r['simulated_mean']:.3g} ({r['simulated_ci95'][0]:.3g}-{r['simulated_ci95'][1]:.3g})"
        lines.append(f"{r['label'][:44]:44} {r['observable']:>16} {m:>26} {s:>26} {r['standardised_residual']:>7.2f} "
                     f"{'yes' if r['implausible'] else '':>4}")
    for g in out["per_rig"]:
        lines.append(f"{g['rig']} {g['observable']}: RMS relative error {100 * g['rms_relative_error']:.1f} %")
    lines.append(f"overall RMS relative error {100 * out['rms_relative_error']:.1f} %")
    lines += ["", *out["sentences"]]
    if "error_before_after" in out:
        t = out["error_before_after"]
        lines.append(f"\nwith {out['with_effect']['effect']} ({out['with_effect']['how']}): overall RMS relative error "
                     f"{100 * t['overall_before']:.1f} % -> {100 * t['overall_after']:.1f} %")
        for r in t["per_rig"]:
            lines.append(f"  {r['rig']} {r['observable']}: {100 * r['rms_relative_error_before']:.1f} % -> "
                         f"{100 * r['rms_relative_error_after']:.1f} %, implausible {r['implausible_before']} -> {r['implausible_after']}")
    return "\n".join(lines)


def _compare_markdown(out) -> str:
    lines = ["# Model vs measurements", "", f"Measurements: `{out['measurements']}`; beancal {out['version']}.", "",
             "## Where the model fails", ""] + [f"- {s}" for s in out["sentences"]] + [
             "", "## Per condition", "", "| condition | observable | measured (95 % CI) | simulated (95 % CI) | z | implausible |",
             "| --- | --- | --- | --- | --- | --- |"]
    for r in out["conditions"]:
        lines.append(f"| {r['label']} | {r['observable']} | {r['measured_mean']:.4g} ({r['measured_ci95'][0]:.4g}–{r['measured_ci95'][1]:.4g}) "
                     f"| {r['simulated_mean']:.4g} ({r['simulated_ci95'][0]:.4g}–{r['simulated_ci95'][1]:.4g}) "
                     f"| {r['standardised_residual']:.2f} | {'yes' if r['implausible'] else ''} |")
    lines += ["", f"Overall RMS relative error: {100 * out['rms_relative_error']:.1f} %."]
    if "error_before_after" in out:
        t = out["error_before_after"]
        lines += ["", f"## With {out['with_effect']['effect']} ({out['with_effect']['how']})", "",
                  "| rig | observable | RMS rel. error before | after | implausible before | after |", "| --- | --- | --- | --- | --- | --- |"]
        for r in t["per_rig"]:
            lines.append(f"| {r['rig']} | {r['observable']} | {100 * r['rms_relative_error_before']:.1f} % | "
                         f"{100 * r['rms_relative_error_after']:.1f} % | {r['implausible_before']} | {r['implausible_after']} |")
        lines.append(f"| overall | | {100 * t['overall_before']:.1f} % | {100 * t['overall_after']:.1f} % | | |")
    lines += ["", *[f"![]({Path(f).name})" for f in out.get("figures", [])]]
    return "\n".join(lines) + "\n"


def cmd_diagnose(args, usage_error) -> int:
    from beans.effects import REGISTRY
    from calibration.compare import compare
    from calibration.diagnose import diagnose
    from calibration.measurements import load_measurements
    from calibration.simulate import simulate_conditions
    from calibration.sweep import write_atomically
    from calibration.workflow import load_params
    overrides, cache = _prepare(args, usage_error)
    try:
        meas = load_measurements(args.measurements)
        params = load_params(args.params)
        candidates = [c.strip() for c in args.effects.split(",")] if args.effects else REGISTRY.names()
        for c in candidates:
            REGISTRY.get(c)
        if args.repeats < 1 or args.grid < 3:
            raise ValueError("--repeats must be >= 1 and --grid >= 3")
        sims = simulate_conditions(meas.conditions(), params, repeats=max(args.repeats, 2), cache=cache,
                                   jobs=args.jobs, setup_overrides=overrides)
        comparison = compare(meas, sims)
        result = diagnose(meas, params, candidates, cache=cache, repeats=args.repeats, per_axis=args.grid,
                          seed=args.seed, jobs=args.jobs, setup_overrides=overrides, progress=not args.no_progress)
    except ValueError as exc:
        raise usage_error(str(exc)) from None
    result["where_it_fails"] = [s["text"] for s in comparison.summary["where_it_fails"]]
    result["version"] = package_version()
    result["measurements"] = meas.source
    if result["verdict"] == "ambiguous":
        result["recommendation"] = _recommend(meas, result, cache, args, overrides)
    if args.report:
        report = Path(args.report)
        fig = _diagnose_figure(result, report / "diagnose.png")
        result["figures"] = [str(fig)]
        write_atomically(report / "diagnose.json", json.dumps(result, indent=2, default=_jsonable))
        write_atomically(report / "diagnose.md", _diagnose_markdown(result))
    if args.json:
        public = {k: result[k] for k in ("verdict", "best", "where_it_fails", "version", "measurements")}
        public["ranking"] = [{k: r[k] for k in ("effect", "params", "heldout_error_base", "heldout_error", "delta_bic",
                                                "p_value")} for r in result["ranking"]]
        for k in ("ambiguous_between", "recommendation", "base", "settings"):
            if k in result:
                public[k] = result[k]
        print(json.dumps(public, indent=2, default=_jsonable))
    else:
        print(_diagnose_text(result))
    return 0


def _recommend(meas, result, cache, args, overrides):
    """Conditions where the two leading candidates' calibrated models differ most (simulated directly)."""
    from beans import ContactParams
    from calibration.measurements import Condition
    from calibration.simulate import simulate_conditions
    a, b = result["ambiguous_between"][:2]
    pa = ContactParams.from_dict(next(r for r in result["ranking"] if r["effect"] == a)["params"])
    pb = ContactParams.from_dict(next(r for r in result["ranking"] if r["effect"] == b)["params"])
    candidates = []
    spans = {"drop": {"drop_height_mm": (50.0, 1000.0)}, "roll": {"release_mm": (20.0, 200.0), "incline_deg": (15.0, 45.0)},
             "slide": {"tilt_rate_deg_s": (0.5, 5.0)}}
    for rig in sorted({c.rig for c in meas.conditions()}):
        for var, (lo, hi) in spans.get(rig, {}).items():
            for v in (lo, hi):
                candidates.append(Condition(rig, ((var, v),)))
    ra = simulate_conditions(candidates, pa, repeats=2, cache=cache, jobs=args.jobs, setup_overrides=overrides)
    rb = simulate_conditions(candidates, pb, repeats=2, cache=cache, jobs=args.jobs, setup_overrides=overrides)
    out = []
    for c in candidates:
        from calibration.measurements import MEASURED_OBSERVABLES
        obs = MEASURED_OBSERVABLES[c.rig][0]
        va = [o["values"][obs] for o in ra[c] if o["status"] == "ok"]
        vb = [o["values"][obs] for o in rb[c] if o["status"] == "ok"]
        if va and vb:
            ma, mb = float(np.mean(va)), float(np.mean(vb))
            out.append({"condition": c.label(), "observable": obs, a: ma, b: mb,
                        "relative_difference": abs(ma - mb) / max(abs(ma), abs(mb), 1e-12)})
    out.sort(key=lambda r: -r["relative_difference"])
    return out[:3]


def _diagnose_figure(result, path):
    from calibration.figures import plt, save_atomically
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    names = ["base"] + [r["effect"] for r in result["ranking"]]
    errs = [result["base"]["heldout_error"]] + [r["heldout_error"] for r in result["ranking"]]
    axes[0].barh(names[::-1], 100 * np.array(errs[::-1]), color=["C0"] * (len(names) - 1) + ["C7"])
    axes[0].set_xlabel("held-out RMS relative error, %")
    axes[0].set_title(f"verdict: {result['verdict']}" + (f" ({result['best']})" if result["best"] else ""), fontsize=10)
    top = result["ranking"][0]
    base_h = {(h["condition"], h["observable"]): h for h in result["base"]["heldout"]}
    labels = [h["condition"] for h in top["heldout"]]
    x = np.arange(len(labels))
    axes[1].bar(x - 0.2, [100 * base_h[(h["condition"], h["observable"])]["relative_error"] for h in top["heldout"]], 0.4,
                label="base model")
    axes[1].bar(x + 0.2, [100 * h["relative_error"] for h in top["heldout"]], 0.4, label=f"with {top['effect']}")
    axes[1].axhline(0, color="k", lw=0.8)
    axes[1].set_xticks(x, labels, rotation=30, ha="right", fontsize=7)
    axes[1].set_ylabel("held-out relative error, %")
    axes[1].legend(fontsize=8)
    return save_atomically(fig, path)


def _diagnose_text(result) -> str:
    lines = [f"verdict: {result['verdict']}" + (f" -- {result['best']}" if result["best"] else ""), ""]
    lines += ["where the base model fails:"] + [f"  {s}" for s in result["where_it_fails"] or ["nowhere beyond the scatter"]]
    b = result["base"]
    lines += ["", f"base model recalibrated: chi2 {b['chi2']:.1f} on {b['dof']} dof (p = {b['p_value']:.3g}), "
                  f"held-out error {100 * b['heldout_error']:.1f} %", "",
              f"{'candidate':32} {'held-out error':>15} {'reduction':>10} {'delta BIC':>10} {'p':>10}"]
    for r in result["ranking"]:
        lines.append(f"{r['effect']:32} {100 * r['heldout_error']:>14.1f}% {100 * r['reduction']:>9.0f}% "
                     f"{r['delta_bic']:>10.1f} {r['p_value']:>10.2g}")
    if result["verdict"] == "effect":
        from beans.effects import REGISTRY
        cls = REGISTRY.get(result["best"])
        top = result["ranking"][0]
        lines += ["", f"{result['best']}: {cls.summary}", "  calibrated: " + ", ".join(
            f"{k} = {v:.4g}" for k, v in top["params"].items() if k.startswith("effects.") or k in result["settings"]["calibrated"]),
                  f"  {cls.explanation}", f"  reference: {cls.reference}"]
    if result.get("ambiguous_between"):
        lines += ["", "candidates that fit about equally: " + ", ".join(result["ambiguous_between"]),
                  "measure next where they disagree most:"]
        lines += [f"  {r['condition']}: {r['relative_difference'] * 100:.0f} % apart" for r in result.get("recommendation", [])]
    return "\n".join(lines)


def _diagnose_markdown(result) -> str:
    text = _diagnose_text(result)
    figs = "".join(f"\n![]({Path(f).name})\n" for f in result.get("figures", []))
    return "# Diagnosis\n\n```\n" + text + "\n```\n" + figs
