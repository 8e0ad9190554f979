"""The text `beancal calibrate steel` prints: what failed first, a row per step (the value with its 95 % CI, the
verification with its CI, the paper's value and error), the set checked on every test, the paper's assumptions
measured, and the paper's sequential answer beside the consistent one. Takes the result's JSON form; computes
nothing that is not in it."""
from __future__ import annotations


def format_steel(result: dict, out) -> str:
    """The bean-steel calibration: what failed first, then a row per step (the value with its 95 % CI, the
    verification with its CI, the paper's value and error), the set checked on every test, and the paper's
    sequential answer beside the consistent one where they differ."""
    lines = [f"bean-steel single-factor calibration ({result['experiment']}, beancal {result['version']}, "
             f"seed stream {result.get('seed_stream', 0)})", ""]
    warnings = result.get("warnings") or []
    if warnings:
        lines += [f"! {w}" for w in warnings] + [""]
    head = (f"{'parameter':28} {'value (95 % CI)':>24} {'runs':>5} {'verification (95 % CI)':>30} {'error':>6} "
            f"{'verdict':>7}   {'paper: value / error':>20}")
    lines += [head, "-" * len(head)]
    for s in result["steps"]:
        lines += _steel_step_lines(s)
    passes = result.get("passes") or []
    if passes:
        last = passes[-1]
        lines += ["", f"the set checked on every test (pass {last['index'] + 1} of {len(passes)}, on the "
                  "verifications' own seeds):"]
        for c in last["checks"]:
            v = c["verification"]
            ci = v.get("ci95")
            lines.append(f"  {c['rig']:6} {c['observable']:18} {v['mean']:.4g} "
                         f"({'-' if not ci else f'{ci[0]:.4g}-{ci[1]:.4g}'}, n {v['n']}) against {v['bench']:g}: "
                         f"{100 * v['relative_error']:.1f} % {'FAILED' if c['failed'] else 'ok'}")
        first = passes[0]
        assumed = [c for c in first["checks"] if c["assumption"] and c["paired_difference"]]
        if assumed:
            lines += ["", "the paper's assumptions, measured at its sequential answer (paired seeds, set - step):"]
            for c in assumed:
                d = c["paired_difference"]
                ci = d.get("ci95")
                verdict = {True: "holds", False: "DOES NOT HOLD", None: "undecided"}[c["assumption_holds"]]
                lines.append(f"  {c['assumption']}: {d['mean']:+.3g} "
                             f"({'-' if not ci else f'{ci[0]:+.3g} to {ci[1]:+.3g}'}, n {d['n']}) {verdict}")
        if len(passes) > 1:
            lines += ["", f"{'':28} {'sequential (the paper)':>24} {'consistent (pass ' + str(len(passes)) + ')':>24}"]
            for k, v in last["params"].items():
                lines.append(f"  {k:26} {first['params'][k]:>24.4f} {v:>24.4f}")
    lines += ["", f"result: {out / 'steel-calibration.json'}; curves: {', '.join(result['figures'])}"]
    return "\n".join(lines)


def _steel_step_lines(s: dict) -> list[str]:
    ci = s.get("ci95")
    value = ("-" if s["value"] is None else
             f"{s['value']:.4f} ({_bound(ci[0])}-{_bound(ci[1])})" if ci else f"{s['value']:.4f}")
    v = s.get("verification") or {}
    vci = v.get("ci95")
    ver = (f"{s['verification_mean']:.2f} ({vci[0]:.2f}-{vci[1]:.2f}, n {v['n']})" if vci
           else f"{s['verification_mean']:.2f} ± {s['verification_std']:.2f}")
    paper = f"{s['paper']['value']:g} / {100 * s['paper']['relative_error']:.1f} %"
    out = [f"{s['param']:28} {value:>24} {sum(s['level_runs']):>5} {ver:>30} {100 * s['relative_error']:>5.1f}% "
           f"{s.get('verdict', 'passed'):>7}   {paper:>20}"]
    a, b, c = s["curve"]
    rounds = ", ".join(f"{r['levels']} x {r['repeats']} on {r['window'][0]:.4g}-{r['window'][1]:.4g}"
                       for r in s.get("rounds", []))
    out.append(f"{'':28} measured {s['observable']} = {s['measured']:g}; curve {a:.4g}x² {b:+.4g}x {c:+.4g} "
               f"(R² {s['r2']:.4f}); sweeps {rounds}")
    if s["status"] != "ok":
        out.append(f"{'':28} NOT CALIBRATED ({s['status']}): {s['message']}; used {s['value_used']:.4g}")
    return out


def _bound(v) -> str:
    return "open" if v is None else f"{v:.4f}"
