"""Text and Markdown renderings of the model checks: compare, diagnose and the effect catalogue.

Functions take the results (``result``: a DiagnosisReport, typed down to its rows; compare's and the catalogue's
JSON forms) and return text; nothing here computes a number that is not in the result. (The report's type is not
imported here: the report imports its renderers.)"""
from __future__ import annotations

import math
from pathlib import Path

from calibration.stats.rules import CLEARLY_BETTER_CHI2, CONFIRMED_MISFIT_SHARE, FAMILY_ALPHA


def compare_text(out: dict) -> str:
    """A ModelCheck's JSON form as a table per condition, RMS errors and sentences; with an effect, before/after."""
    lines = [f"compare: {out['measurements']} ({len(out['conditions'])} conditions, {out['repeats']} simulated seeds each)",
             f"{'condition':44} {'observable':>16} {'measured (95% CI)':>26} {'simulated (95% CI)':>26} {'z':>7} {'I>3':>4}"]
    for r in out["conditions"]:
        m = _mean_ci(r["measured_mean"], r["measured_ci95"], r["measured_n"])
        s = _mean_ci(r["simulated_mean"], r["simulated_ci95"], r["simulated_n"])
        z = r["standardised_residual"]
        z = f"{z:>7.2f}" if z is not None and math.isfinite(z) else f"{'-':>7}"
        lines.append(f"{r['label'][:44]:44} {r['observable']:>16} {m:>26} {s:>26} {z} "
                     f"{'yes' if r['implausible'] else '':>4}")
    for g in out["per_rig"]:
        lines.append(f"{g['rig']} {g['observable']}: RMS relative error {_pct(g['rms_relative_error'])}")
    lines.append(f"overall RMS relative error {_pct(out['rms_relative_error'])}")
    lines += ["", *out["sentences"]]
    if "error_before_after" in out:
        t = out["error_before_after"]
        lines.append(f"\nwith {out['with_effect']['effect']} ({out['with_effect']['how']}): overall RMS relative error "
                     f"{_pct(t['overall_before'])} -> {_pct(t['overall_after'])}")
        for r in t["per_rig"]:
            lines.append(f"  {r['rig']} {r['observable']}: {_pct(r['rms_relative_error_before'])} -> "
                         f"{_pct(r['rms_relative_error_after'])}, implausible {r['implausible_before']} -> {r['implausible_after']}")
    lines += [f"note: {n}" for n in out.get("notes", [])]
    return "\n".join(lines)

def _mean_ci(mean, ci, n, digits: int = 3) -> str:
    """A mean with its 95 % CI, or with its n where one value has none ("70 (n 1)", never "70 (nan-nan)")."""
    if mean is None or not math.isfinite(mean):
        return "-"
    if ci is None or any(v is None or not math.isfinite(v) for v in ci):
        return f"{mean:.{digits}g} (n {n})"
    dash = "-" if digits == 3 else "–"
    return f"{mean:.{digits}g} ({ci[0]:.{digits}g}{dash}{ci[1]:.{digits}g})"


def _pct(fraction) -> str:
    """A relative error as a percentage; "n/a" where there is none (every run failed: see the notes)."""
    return f"{100 * fraction:.1f} %" if fraction is not None and math.isfinite(fraction) else "n/a"

def compare_markdown(out: dict) -> str:
    lines = ["# Model vs measurements", "", f"Measurements: `{out['measurements']}`; beancal {out['version']}.", "",
             "## Where the model fails", ""] + [f"- {s}" for s in out["sentences"]] + [
             "", "## Per condition", "", "| condition | observable | measured (95 % CI) | simulated (95 % CI) | z | implausible |",
             "| --- | --- | --- | --- | --- | --- |"]
    for r in out["conditions"]:
        z = r["standardised_residual"]
        lines.append(f"| {r['label']} | {r['observable']} | "
                     f"{_mean_ci(r['measured_mean'], r['measured_ci95'], r['measured_n'], 4)} | "
                     f"{_mean_ci(r['simulated_mean'], r['simulated_ci95'], r['simulated_n'], 4)} | "
                     f"{f'{z:.2f}' if z is not None and math.isfinite(z) else '-'} | {'yes' if r['implausible'] else ''} |")
    lines += ["", f"Overall RMS relative error: {_pct(out['rms_relative_error'])}."]
    lines += [f"Note: {n}" for n in out.get("notes", [])]
    if "error_before_after" in out:
        t = out["error_before_after"]
        lines += ["", f"## With {out['with_effect']['effect']} ({out['with_effect']['how']})", "",
                  "| rig | observable | RMS rel. error before | after | implausible before | after |", "| --- | --- | --- | --- | --- | --- |"]
        for r in t["per_rig"]:
            lines.append(f"| {r['rig']} | {r['observable']} | {_pct(r['rms_relative_error_before'])} | "
                         f"{_pct(r['rms_relative_error_after'])} | {r['implausible_before']} | {r['implausible_after']} |")
        lines.append(f"| overall | | {_pct(t['overall_before'])} | {_pct(t['overall_after'])} | | |")
    lines += ["", *[f"![]({Path(f).name})" for f in out.get("figures", [])]]
    return "\n".join(lines) + "\n"

def diagnose_text(result) -> str:
    """A DiagnosisReport: the verdict, where the base model fails, the ranking, what to do next."""
    lines = [f"verdict: {result.verdict}" + (f" -- {result.best}" if result.best else ""), ""]
    lines += ["where the base model fails:"] + [f"  {s}" for s in result.where_it_fails or ["nowhere beyond the scatter"]]
    b = result.base
    lines += ["", f"base model recalibrated: chi2 {b.chi2:.1f} on {b.dof} dof (p = {b.p_value:.3g}), "
                  f"held-out error {100 * b.heldout_error:.1f} %, beyond noise {100 * b.heldout_misfit:.1f} %",
              *[f"  {rig} recalibrates {r['parameter']}: {r['because']}"
                for rig, r in result.settings.get("recalibrated", {}).items()], "",
              "held-out error: leave one condition out, predict it; beyond noise: the part the measured means' and",
              "the emulators' uncertainty do not account for (what a model answers for); reduction: of that part.", "",
              f"{'candidate':32} {'held-out error':>15} {'beyond noise':>13} {'reduction':>10} {'delta BIC':>10} "
              f"{'p':>10}"]
    for r in result.ranking:
        lines.append(f"{r.effect:32} {100 * r.heldout_error:>14.1f}% {100 * r.heldout_misfit:>12.1f}% "
                     f"{100 * r.reduction:>9.0f}% {r.delta_bic:>10.1f} {r.p_value:>10.2g}"
                     + ("  (best at its null: the base model, no explanation)" if r.at_null and r.acts else ""))
    lines += _screen_text(result.settings.get("screen", {}))
    if result.verdict == "effect":
        from beans.effects import REGISTRY
        cls = REGISTRY.get(result.best)
        # the named effect's row: a candidate with a lower chi2 that failed the held-out guard can rank above it
        top = result.candidate(result.best)
        lines += ["", f"{result.best}: {cls.summary}", "  calibrated: " + ", ".join(
            f"{k} = {v:.4g}" for k, v in top.params.items() if k.startswith("effects.") or k in result.settings["calibrated"]),
                  f"  {cls.explanation}", f"  reference: {cls.reference}"]
        if len(b.heldout_error_by_rig) > 1:
            after = top.heldout_error_by_rig
            lines += ["  held-out error by rig, base model -> with it: " + ", ".join(
                f"{rig} {100 * e:.1f} % -> {100 * after[rig]:.1f} %" for rig, e in b.heldout_error_by_rig.items())]
        if cls.look_alikes:
            lines += [f"  rule out first: {cls.look_alikes}"]
    if result.power:
        lines += ["", "what these data would have detected (80 % of the time at the verdict's p < "
                      f"{result.settings.get('p_threshold', FAMILY_ALPHA):.2g}), the smallest strength:"]
        lines += [f"  {_detection_text(entry)}" for entry in result.power]
        lines += ["  (a wider range of the condition, e.g. drop heights to 1000 mm, also sharpens the test: an effect",
                  "  that grows with speed or distance shows most at the ends)"]
    if result.ambiguous_between:
        lines += ["", "candidates that fit about equally: " + ", ".join(result.ambiguous_between),
                  "measure next where they disagree most:"]
        lines += _recommendation_text(result, *result.ambiguous_between[:2])
    elif result.recommendation and result.recommended_between:
        a, b, *look_alikes = result.recommended_between
        top = result.candidate(a)
        if result.verdict == "none":
            also = f" and {look_alikes[0]} (the next nearest) cannot mimic it" if look_alikes else ""
            lines += ["", f"nearest to being named: {a} (p = {top.p_value:.2g}, named below "
                          f"{result.settings.get('p_threshold', FAMILY_ALPHA):.2g}); if it is there, it shows most "
                          f"where it and the {b} disagree{also}:"]
        else:
            lines += ["", f"{a} is named but not yet confirmed: its held-out error fell only "
                          f"{100 * top.heldout_error_base:.1f} % -> {100 * top.heldout_error:.1f} %, the part "
                          f"beyond noise by {100 * top.reduction:.0f} % (confirmed from "
                          f"{100 * (1 - CONFIRMED_MISFIT_SHARE):.0f} %); measure next where it and the {b} disagree "
                          "most:"]
        lines += _recommendation_text(result, a, b, *look_alikes)
    return "\n".join(lines)


def _recommendation_text(result, a: str, b: str, *others: str) -> list[str]:
    """The recommended conditions that tell model ``a`` from ``b`` (and ``others``), one line each, and what the
    best of them can do once both are refitted."""
    lines = []
    recommended = result.recommendation or []
    if not recommended:   # never a silent gap: say why there is nothing to add
        return ["  none to offer: no measured rig has a condition a bench can vary that is not measured already "
                "(each rig's condition_spans in calibration/bench_tests/entries.py)"]
    for r in recommended:
        unit = r["observable"].rsplit("_", 1)[-1]
        apart = f"{r['relative_difference'] * 100:.0f} % apart"
        if r.get("separation_se") is not None:
            apart += f"; {r['separation_se']:.1f} standard errors of a mean of your replicates"
        if r.get("separation_after_refit_se") is not None:
            apart += f", {r['separation_after_refit_se']:.1f} once both models are refitted to it"
        rest = "".join(f", {r[o]:.4g} with {o}" for o in others if o in r)
        lines.append(f"  {r['condition']}: {r['observable']} {r[a]:.4g} {unit} with {a}, {r[b]:.4g} with {b}{rest} "
                     f"({apart})")
    best = max((r["separation_after_refit_se"] for r in recommended
                if r.get("separation_after_refit_se") is not None), default=None)
    if best is not None and best ** 2 < CLEARLY_BETTER_CHI2:
        lines += [f"  no single condition in the spans separates them by fit once both are refitted (the best by "
                  f"{best:.1f} se, a chi-square gap of {best ** 2:.1f} where {CLEARLY_BETTER_CHI2:g} names one); "
                  "these are ranked by how far apart the two predict them before refitting, which the held-out "
                  "check tests"]
    return lines


def _screen_text(screen: dict) -> list[str]:
    """The candidates screened out of a rig (diagnosis/screen.py), with the shift that put them out."""
    out = [f"{name} on {rig} ({r['shift_in_measured_se']:.2g} se)" for name, rigs in screen.items()
           for rig, r in rigs.items() if not r["acts"]]
    if not out:
        return []
    return ["", "screened out (at its strongest, against the base model on the same seeds, it moves that rig's "
                "conditions by less than one measured se; the base model's emulators serve it there, at no run):",
            "  " + ", ".join(out)]


def _detection_text(entry: dict) -> str:
    """One candidate's detection limit in words (diagnose.detection_limits)."""
    name, unit = entry["strength"].split(".")[-1], entry["unit"]
    low, high = entry["range"]
    if entry["detectable"] is None:
        return f"{entry['effect']}: {entry.get('note', 'not testable here')}"

    def at(v):
        return f"not even at {high:g} {unit} (the top of its range)" if v is None else f"{name} >= {v:.3g} {unit}"
    limits = entry["detectable"]
    text = (f"{entry['effect']}: {at(limits['1x replicates'])}; with 2x the replicates {at(limits['2x replicates'])},"
            f" 4x {at(limits['4x replicates'])} (range {low:g}-{high:g} {unit})")
    if entry.get("emulator_limited"):
        text += "; the emulators' uncertainty limits this: raise --max-repeats"
    return text

def diagnose_markdown(result, figures=()) -> str:
    text = diagnose_text(result)
    figs = "".join(f"\n![]({Path(f).name})\n" for f in figures)
    return "# Diagnosis\n\n```\n" + text + "\n```\n" + figs

def format_effects(catalogue: list[dict]) -> str:
    """The effect catalogue: each effect's parameters with bounds and units, its physics and a reference."""
    lines = []
    for e in catalogue:
        opt_in = "" if e.get("default_candidate", True) else " [opt-in: diagnose tests it only when named in --effects]"
        lines.append(f"{e['name']}: {e['summary']}{opt_in}")
        for key, p in e["parameters"].items():
            lines.append(f"    {p['key']:52s} [{p['low']:g}, {p['high']:g}] {p['unit']}, default {p['default']:g}: {p['help']}")
        lines.append(f"  {e['explanation']}")
        lines.append(f"  reference: {e['reference']}\n")
    return "\n".join(lines)
