"""The reproduce report (Markdown) and its summary (text), from a Reproduction's JSON form: the bean-steel
calibration, the bean-bean check or calibration (the paper's or the waves'), the paper's Table 4 reanalysed.

Functions take results' JSON forms (dicts) and return text; nothing here computes a number that is not in the
result."""
from __future__ import annotations

from pathlib import Path

from calibration.data.limits import MAX_VERIFICATION_RUNS
from calibration.data.paper import paper_data
from calibration.paper.render import format_number, target_set_sentence
from calibration.paper.steel_step import SOLUTION_SHARE
from calibration.waves.render import format_waves


# The paper's own verification errors, by rig (its bean-steel steps and its bean-bean optimum).
def _paper_errors() -> dict:
    ref = paper_data()["reference"]
    steel = {r: ref["bean_steel"][k]["relative_error"] for r, k in
             (("drop", "restitution"), ("slide", "static_friction"), ("roll", "rolling_friction"))}
    return {**steel, "repose": ref["bean_bean"]["relative_error"]}


def _title(result: dict) -> str:
    if result["method"] == "check":
        n = result["bean_bean_check"]["n_seeds"]
        return f"bean-steel calibrated, the paper's Table 4 reanalysed, its bean-bean values checked on {n}-bean heaps"
    return f"the paper's method, bean-bean by {result['method']} ({result['preset']} preset)"


def markdown_report(result: dict) -> str:
    steel, bean, check = result["steel"], result["bean"], result.get("bean_bean_check")
    lines = [f"# beancal reproduce: {_title(result)}", "",
             f"beancal {result['version']}. Experiment: {result['experiment']}. Wall time "
             f"{result['wall_s'] / 60:.1f} min, " + (f"{result['jobs']} job(s)." if result["jobs"] else "one job a core.")]
    if bean is not None:
        lines[-1] += (f" Repose rig: {bean['setup']['n_seeds']} beans, tube {bean['setup']['cylinder_diameter_mm']:g} mm,"
                      f" lift {bean['setup']['lift_speed_mm_s']:g} mm/s.")
    if result["method"] == "check":
        lines += ["", "The bean-steel parameters are calibrated here (the paper's single-factor method on the drop, "
                  "slide and roll tests). The bean-bean parameters are **not** calibrated by this run: the paper's "
                  f"values are checked on {check['n']} heaps of {check['n_seeds']} beans, "
                  "and the paper's own CCD (Table 4) is reanalysed. How to calibrate them: "
                  "\"Calibrating the bean-bean parameters\" below."]
    warnings = result.get("warnings") or []
    if warnings:
        lines[2:2] = ["**Read this first:**", ""] + [f"- {w}" for w in warnings] + [""]
    lines += ["", "## Side by side", "", "| quantity | paper | ours | difference |", "| --- | ---: | ---: | ---: |"]
    for r in result["side_by_side"]:
        d = r["difference"]
        dtxt = "-" if d is None else (f"{100 * d:+.1f} %" if r["difference_kind"] == "relative" else f"{d:+.4g}")
        unit = f" {r['unit']}" if r["unit"] else ""
        lines.append(f"| {r['quantity']} | {format_number(r['paper'])}{unit} | {format_number(r['ours'])}{unit} | {dtxt} |")
    lines += _verification_table(result["verification"])
    lines += _steel_section(steel)
    lines += ["", "## Parameters", "", "| key | value | source |", "| --- | ---: | --- |"]
    lines += [f"| `{k}` | {v:.4f} | {result['params_source'][k]} |" for k, v in result["params"].items()]
    if bean is not None and bean.get("method") == "waves":
        lines += ["", "## Bean-bean set (history matching in waves)", "", "```",
                  format_waves(bean, Path(result["out"])), "```"]
    elif bean is not None:
        lines += ["", "## Bean-bean response surfaces", ""]
        for name, f in bean["fits"].items():
            a = f["anova"]
            lof = a["anova"].get("lack_of_fit", {})
            lines.append(f"- **{name}** = {f['equation']}  (R² {a['r2']:.4f}, adj. {a['r2_adj']:.4f}, pred. "
                         f"{a['r2_pred']:.4f}; lack of fit p {format_number(lof.get('p'))})")
        lines += ["", target_set_sentence(bean["optimum_angle_surface"], bean["measured_deg"])]
    if check:
        lines += _check_section(check)
    lines += _table4_section(result["paper_check"])
    if result["method"] == "check" or result["preset"] != "paper":
        lines += _full_calibration_section(result)
    return _markdown_tail(lines, result, steel, bean)


def _verification_table(verification: dict) -> list[str]:
    """Every verification with its 95 % CI beside its error, and the paper's own error for that test."""
    paper = _paper_errors()
    lines = ["", "## Verifications", "",
             "Each bean-steel verification started with the step's repeats and ran more until its 95 % CI "
             "half-width was at most the paper's own verification error for that test (at most "
             f"{MAX_VERIFICATION_RUNS} runs); the bean-bean entry ran the stated number of heaps.", "",
             "The bean-steel rows are the final parameter set re-run on each test; a test fails when its CI "
             "excludes the bench and its error exceeds the paper's.", "",
             "| test | observable | bench | mean | sd | n | 95 % CI | error | paper's error | verdict |",
             "| --- | --- | ---: | ---: | ---: | ---: | --- | ---: | ---: | --- |"]
    for rig, v in verification.items():
        ci = v["ci95"]
        verdict = {True: "**FAILED**", False: "passed"}.get(v.get("failed"), "-")
        lines.append(f"| {rig} | {v['observable']} | {v['bench']:g} | {v['mean']:.4g} | {format_number(v['sd'], 3)} | {v['n']} | "
                     f"{'-' if ci is None else f'{ci[0]:.4g}-{ci[1]:.4g}'} | {100 * v['relative_error']:.1f} % | "
                     f"{100 * paper[rig]:.2f} % | {verdict} |")
    return lines


def _steel_section(steel: dict) -> list[str]:
    """The bean-steel answer: each value with its 95 % CI, the sweeps that gave it, the paper's assumptions
    measured, and the paper's sequential answer beside the consistent one."""
    passes = steel.get("passes") or []
    lines = ["", "## Bean-steel: the values and their uncertainty", "",
             "Each value's 95 % CI is a bootstrap over the runs of its levels (every level its own seeds), the "
             "curve refitted and solved again each time; close levels were added around the solution until the CI, "
             "mapped onto the response by the curve's slope, was within "
             f"{round(100 * SOLUTION_SHARE)} % of the paper's verification error. Seed stream "
             f"{steel.get('seed_stream', 0)}.", "",
             "| parameter | value | 95 % CI | ± on the response | runs | sweeps | step's verification | verdict |",
             "| --- | ---: | --- | ---: | ---: | --- | --- | --- |"]
    for s in steel["steps"]:
        ci, iv, v = s.get("ci95"), s.get("interval") or {}, s.get("verification") or {}
        vci = v.get("ci95")
        rounds = "; ".join(f"{r['levels']}×{r['repeats']} on {r['window'][0]:.4g}-{r['window'][1]:.4g}"
                           for r in s.get("rounds", []))
        lines.append(f"| `{s['param']}` | {format_number(s['value'])} | "
                     f"{'-' if not ci else f'{format_number(ci[0])}-{format_number(ci[1])}'} | {format_number(iv.get('response_half_width'), 3)} | "
                     f"{sum(s['level_runs'])} | {rounds} | {s['verification_mean']:.4g} "
                     f"({'-' if not vci else f'{vci[0]:.4g}-{vci[1]:.4g}'}, n {v.get('n')}) | "
                     f"{'**FAILED**: ' + s['reason'] if s.get('verdict') == 'failed' else 'passed'} |")
    if passes:
        assumed = [c for c in passes[0]["checks"] if c["assumption"] and c["paired_difference"]]
        if assumed:
            lines += ["", "The paper's assumptions, measured at its sequential answer: each test re-run at the "
                      "whole set on its verification's seeds (paired differences, set minus step):", "",
                      "| assumption | test | paired difference | 95 % CI | n | holds |", "| --- | --- | ---: | --- | ---: | --- |"]
            for c in assumed:
                d = c["paired_difference"]
                ci = d.get("ci95")
                lines.append(f"| {c['assumption']} | {c['rig']} | {d['mean']:+.3g} | "
                             f"{'-' if not ci else f'{ci[0]:+.3g} to {ci[1]:+.3g}'} | {d['n']} | "
                             f"{ {True: 'yes', False: '**no**', None: 'undecided'}[c['assumption_holds']]} |")
        if len(passes) > 1:
            lines += ["", f"The paper's sequential answer did not reproduce every test at once, so every step was "
                      f"solved again with the others at their calibrated values ({len(passes)} passes; consistent: "
                      f"{'yes' if passes[-1]['consistent'] else '**no**'}):", "",
                      "| parameter | sequential (the paper's method) | consistent |", "| --- | ---: | ---: |"]
            lines += [f"| `{k}` | {passes[0]['params'][k]:.4f} | {v:.4f} |" for k, v in passes[-1]["params"].items()]
    return lines


def _check_section(check: dict) -> list[str]:
    ci = check["ci95"]
    return ["", f"## The paper's bean-bean values on heaps of {check['n_seeds']} beans", "",
            "| heaps | beans a heap | mean deg | sd deg | 95 % CI deg | bench deg | error | the paper's EDEM deg |",
            "| ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: |",
            f"| {check['n']} | {check['n_seeds']} | {check['mean']:.2f} | {format_number(check['sd'], 3)} | "
            f"{'-' if ci is None else f'{ci[0]:.2f}-{ci[1]:.2f}'} | {check['bench']:g} | "
            f"{100 * check['relative_error']:.1f} % | {check['edem_deg']:g} |", "",
            "Heaps (deg): " + ", ".join(f"{a:.2f}" for a in check["angles_deg"]) + ".", "", check["sentence"] + "."]


def _table4_section(checks: list[dict]) -> list[str]:
    """The paper's CCD (Table 4 as printed) refitted: eq. (13) term by term, Table 5, the optimum."""
    by = {c["what"]: c for c in checks}
    eq13, t5 = by.get("eq. (13) refitted from Table 4"), by.get("Table 5 ANOVA from Table 4")
    opt = by.get("eq. (13)'s minimum inside eq. (14)'s bounds")
    if not (eq13 and t5):
        return []
    lines = ["", "## The paper's Table 4 reanalysed", "",
             "The paper's 23 CCD runs as printed, refitted with the full quadratic (no simulation): eq. (13) and "
             "Table 5 should come back.", "", "| eq. (13) term | printed | refitted from Table 4 |", "| --- | ---: | ---: |"]
    for term, stated in eq13["stated"].items():
        rec = eq13["recomputed"][term]
        flag = "" if abs(rec - stated) <= 0.011 else " **differs**"
        lines.append(f"| {term} | {stated:g} | {rec:g}{flag} |")
    lines += ["", "| Table 5 | printed | recomputed |", "| --- | ---: | ---: |"]
    lines += [f"| {k.replace('_', ' ')} | {v:g} | {t5['recomputed'][k]:g} |" for k, v in t5["stated"].items()]
    lines += ["", f"Table 5 {'is reproduced' if t5['agrees'] else 'is **not** reproduced'} from Table 4."]
    if eq13["note"]:
        lines[-1] += f" Eq. (13) as printed has a misprint ({eq13['note']})."
    if opt is not None:
        lines += ["", f"Optimum: the paper reports {opt['stated']}; the refitted surface's minimum inside eq. (14)'s "
                  f"bounds is at {opt['recomputed']}" + (f" ({opt['note']})." if opt["note"] else ".")]
    return lines


def _full_calibration_section(result: dict) -> list[str]:
    """How to calibrate the bean-bean parameters for real: commands and their measured wall times."""
    wall = result["full_scale_wall"]
    return ["", "## Calibrating the bean-bean parameters", "",
            "A heap of the bench's 1000 beans takes ~5.5 min on one core and scatters ~1.7 deg, so a bean-bean "
            "calibration at full scale takes hours on a laptop. Measured on 2 cores (docs/runs-and-speed.md, docs/waves.md):", "",
            f"- `beancal reproduce --method paper` (the paper's steepest ascent, CCD, surfaces): {wall['paper']}.",
            f"- `beancal reproduce --method waves` (history matching; says which values the angle rules out): "
            f"{wall['waves']}.",
            "- On a cluster: start a dask.distributed scheduler and workers, then add `--scheduler tcp://HOST:PORT`; "
            "each wave's heaps run side by side.",
            "- Either is resumable: finished heaps stay in the run cache, so a stopped run restarted redoes nothing "
            "that finished.", "",
            "One angle of repose cannot pin three parameters: at this scatter many values in the paper's box "
            "reproduce the bench (the waves say which); other bean-bean tests narrow them "
            "(`calibrate bean --method waves --measurements M.csv`)."]


def _markdown_tail(lines: list, result: dict, steel: dict, bean: dict | None) -> str:
    """Warnings, the paper check and the figures: the end of every reproduce report."""
    notes = [] if bean is None else bean["notes"]
    if notes or any(s["status"] != "ok" for s in steel["steps"]):
        lines += ["", "## Warnings", ""]
        lines += [f"- {s['param']}: {s['message']}" for s in steel["steps"] if s["status"] != "ok"]
        lines += [f"- {n}" for n in notes]
    if bean is not None and bean["failures"]:
        lines += [f"- {len(bean['failures'])} repose runs failed, e.g. {bean['failures'][0]['reason']}"]
    lines += ["", "## Paper check", "", "The paper's own derived numbers recomputed from its own inputs:", "",
              "| check | stated | recomputed | agrees | note |", "| --- | --- | --- | --- | --- |"]
    for c in result["paper_check"]:
        if isinstance(c["stated"], dict):   # eq. (13) and Table 5: term by term in their own section
            stated = recomputed = "term by term above"
        else:
            stated, recomputed = format_number(c["stated"]), format_number(c["recomputed"])
        lines.append(f"| {c['what']} | {stated} | {recomputed} | {'yes' if c['agrees'] else '**no**'} | {c['note']} |")
    lines += ["", "## Figures", ""] + [f"![{Path(p).stem}]({Path(p).relative_to(result['out'])})" for p in result["figures"]]
    return "\n".join(lines) + "\n"


def format_summary(result: dict) -> str:
    lines = [f"beancal reproduce ({_title(result)}): {result['wall_s'] / 60:.1f} min; report {result['out']}/report.md",
             ""]
    if result.get("warnings"):
        lines += [f"! {w}" for w in result["warnings"]] + [""]
    lines += [f"{'quantity':70} {'paper':>10} {'ours':>10} {'difference':>11}", "-" * 104]
    for r in result["side_by_side"]:
        d = r["difference"]
        dtxt = "-" if d is None else (f"{100 * d:+.1f} %" if r["difference_kind"] == "relative" else f"{d:+.4g}")
        lines.append(f"{r['quantity'][:70]:70} {format_number(r['paper']):>10} {format_number(r['ours']):>10} {dtxt:>11}")
    if result.get("bean_bean_check"):
        lines += ["", "bean-bean check: " + result["bean_bean_check"]["sentence"]]
    flags = [c for c in result["paper_check"] if not c["agrees"]]
    lines += ["", f"paper check: {len(flags)} of {len(result['paper_check'])} of the paper's derived numbers disagree "
              "with its own inputs (see the report)"]
    if result["method"] == "check":
        lines.append("bean-bean: the paper's values, checked, not calibrated; the report says how to calibrate them "
                     f"(--method paper, {result['full_scale_wall']['paper']} on 2 cores)")
    return "\n".join(lines)
