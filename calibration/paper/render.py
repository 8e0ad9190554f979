"""Text renderings of the paper's method: the bean-bean calibration and the response surface fit (``rsm fit``);
the bean-steel calibration's is render_steel.py, the reproduce report's calibration.reproduce.render.

Functions take results' JSON forms (dicts) and return text; nothing here computes a number that is not in the
result."""
from __future__ import annotations

import math

from calibration.bean_bean.problem import FACTORS
from calibration.data.paper import paper_data


def format_bean(r: dict, out) -> str:
    """The bean-bean calibration: the ascent, both surfaces, both verified optima, the notes."""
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
    bb = paper_data()["reference"]["bean_bean"]
    lines.append(f"paper: ({bb['restitution']:g}, {bb['static_friction']:g}, {bb['rolling_friction']:g}) -> "
                 f"{bb['simulated_repose_deg']:g} deg, {100 * bb['relative_error']:.2f} %; "
                 f"result: {out / 'bean-calibration.json'}")
    return "\n".join(lines)

def target_set_sentence(oa: dict, measured_deg: float) -> str:
    """What the angle surface's target set says about uniqueness: no, one or many grid points."""
    n, tol = oa["target_set_size"], oa["tolerance_deg"]
    if n == 0:
        return (f"The angle surface does not reach the bench angle ({measured_deg:g} deg) within ±{tol} deg anywhere "
                f"in the design box (25³ grid points); the point reported is its closest approach, "
                f"{oa['value']:.2f} deg.")
    where = f"within ±{tol} deg on {n} of 25³ grid points in the design box"
    if n == 1:
        return f"The angle surface reaches the bench angle {where}: a single combination."
    return (f"The angle surface reaches the bench angle {where}: the calibration is not unique; "
            "the point reported is the member nearest the design centre.")

def format_number(v, digits=4):
    if v is None:
        return "-"
    if isinstance(v, float):
        return "nan" if not math.isfinite(v) else f"{v:.{digits}g}"
    return str(v)

def format_fit(fit) -> str:
    """An RsmFit: the equation in natural and coded units and the ANOVA table."""
    result = fit.to_dict()
    lines = [f"quadratic response surface of {result['response']} on "
             + ", ".join(f"{k} = {v}" for k, v in result["factors"].items()) + f" ({result['runs']} runs)",
             f"natural units: {result['response']} = {result['equation']}",
             "coded units (" + ", ".join(f"{k}: {c:.4g} ± {s:.4g}" for k, c, s in zip(
                 result["factors"], result["coding"]["center"], result["coding"]["step"])) + "):",
             "  " + ", ".join(f"{t} {v:.4f}" for t, v in result["coefficients_coded"].items()), "",
             fit.anova.format()]
    if "plots" in result:
        lines.append("plots: " + ", ".join(result["plots"]))
    return "\n".join(lines)
