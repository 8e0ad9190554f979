"""Recompute the paper's own derived numbers from its own inputs and flag each one that disagrees.

No simulation: eq. (1)-(2) from the mean dimensions, Table 1's G = E / (2 (1 + nu)), eq. (7) from H1 and H2,
tan of the slide angle, eq. (10) from S, beta and L, the roots of eqs. (8), (9) and (11) at the bench values,
eq. (13) refitted from Table 4, Table 5 from the same fit, eq. (13)'s minimum inside eq. (14)'s bounds and its
value at the reported optimum, and the spacing of Table 3's axial levels. Every stated number comes from
assets/paper.toml ([paper_claims] and the bench/reference tables); docs/paper-notes.md lists the known errata.
"""
from __future__ import annotations

import math

import numpy as np

from calibration.data.paper import paper_data, paper_table


def _check(what, formula, stated, recomputed, *, rel_tol=None, abs_tol=None, note=""):
    stated_arr, rec_arr = np.atleast_1d(np.asarray(stated, float)), np.atleast_1d(np.asarray(recomputed, float))
    diff = np.abs(stated_arr - rec_arr)
    tol = abs_tol if abs_tol is not None else rel_tol * np.abs(stated_arr)
    agrees = bool(np.all(diff <= tol))
    return {"what": what, "formula": formula, "stated": stated, "recomputed": recomputed, "agrees": agrees,
            "tolerance": abs_tol if abs_tol is not None else f"{100 * rel_tol:g} %", "note": "" if agrees else note}


def _roots(coeffs, target, lo=0.0, hi=2.0):
    a, b, c = coeffs
    r = np.roots([a, b, c - target])
    real = sorted(float(x.real) for x in r if abs(x.imag) < 1e-9 and lo <= x.real <= hi)
    return real


def paper_checks() -> list[dict]:
    """Every check of the paper's derived numbers: its inputs' formulas, Table 4's surface, Table 3's codes."""
    d = paper_data()
    return [*_input_checks(d), *_table4_checks(d["paper_claims"]), _table3_check()]


def _input_checks(d: dict) -> list[dict]:
    """Eqs. (1), (2), (7), (10), Table 1 and the seed mass from the paper's inputs; the calibration curves' roots."""
    claims = d["paper_claims"]
    bench, ref = d["bench"], d["reference"]
    out = []
    L, W, T = (d["bean"]["size"][k] for k in ("length_mm", "width_mm", "thickness_mm"))
    de = (L * W * T) ** (1 / 3)
    out.append(_check("equivalent diameter, eq. (1)", "(L W T)^(1/3) of the mean dimensions", claims["equivalent_diameter_mm"],
                      round(de, 3), abs_tol=0.01))
    out.append(_check("sphericity, eq. (2)", "(L W T)^(1/3) / L of the mean dimensions", claims["sphericity_pct"],
                      round(100 * de / L, 2), abs_tol=0.3,
                      note="the paper averages per seed; the mean dimensions give a slightly different value"))
    bean = d["materials"]["bean"]
    out.append(_check("bean shear modulus, Table 1", "G = E / (2 (1 + nu))", bean["shear_modulus_mpa"],
                      round(bean["elastic_modulus_mpa"] / (2 * (1 + bean["poisson_ratio"])), 2), abs_tol=0.05))
    mass_ellipsoid = math.pi / 6 * L * W * T * d["bean"]["mass"]["density_kg_m3"] * 1e-6  # g
    out.append(_check("seed mass from density", "pi/6 L W T rho vs thousand-seed weight / 1000",
                      d["bean"]["mass"]["thousand_seed_weight_g"] / 1000, round(mass_ellipsoid, 4), rel_tol=0.02,
                      note="an ellipsoid of the mean dimensions at the stated density is 8.5 % lighter than the weighed seed"))
    H1, H2 = bench["drop"]["drop_height_mm"], bench["drop"]["rebound_mm"]
    out.append(_check("restitution from the drop test, eq. (7)", "sqrt(H2 / H1)", claims["eq7_restitution"],
                      round(math.sqrt(H2 / H1), 4), abs_tol=0.0051, note="sqrt(71/360) = 0.444, not 0.429"))
    alpha = bench["slide"]["slide_angle_deg"]
    out.append(_check("static friction from the slide angle", "tan(alpha)", claims["slide_tan"],
                      round(math.tan(math.radians(alpha)), 4), abs_tol=0.0051, note="tan 24.15 deg = 0.448"))
    S, beta = bench["roll"]["release_mm"], math.radians(bench["roll"]["incline_deg"])
    L10 = bench["roll"]["roll_distance_eq10_mm"]
    out.append(_check("rolling friction from the roll test, eq. (10)", f"S sin(beta) / (S cos(beta) + L), L = {L10} mm",
                      claims["eq10_rolling_friction"], round(S * math.sin(beta) / (S * math.cos(beta) + L10), 4),
                      abs_tol=0.0051))
    for key, eq, target, claim in (("restitution", "(8)", H2, "eq8_root"),
                                   ("static_friction", "(9)", alpha, "eq9_root"),
                                   ("rolling_friction", "(11)", bench["roll"]["roll_distance_mm"], "eq11_root")):
        coeffs = ref["bean_steel"][key]["curve"]
        lo, hi = ref["bean_steel"][key]["range"]
        roots = _roots(coeffs, target, lo - 0.5 * (hi - lo), hi + 2 * (hi - lo))
        rec = min(roots, key=lambda r: abs(r - claims[claim])) if roots else float("nan")
        out.append(_check(f"bean-steel {key.replace('_', ' ')}: root of eq. {eq} at the bench value {target:g}",
                          f"{coeffs[0]:g} x^2 + {coeffs[1]:g} x + {coeffs[2]:g} = {target:g}", claims[claim],
                          round(rec, 4), abs_tol=0.0051,
                          note=f"the printed curve gives {rec:.4g} at the bench value; the printed equation and the "
                               "stated result do not belong together"))
    return out


def _table4_checks(claims: dict) -> list[dict]:
    """Eq. (13), Table 5's ANOVA and the optimum inside eq. (14)'s bounds, recomputed from Table 4."""
    from rsm import QuadraticRSM, anova, optimize_surface
    out = []
    t4 = paper_table("table4_ccd.csv", ["A", "B", "C", "delta_pct"])
    X, y = t4[:, :3], t4[:, 3]
    model = QuadraticRSM(factor_names=["A", "B", "C"]).fit(X, y)
    terms = claims["eq13_terms"]
    rec = [round(model.coef_[t], 2) for t in terms]
    eq13 = _check("eq. (13) refitted from Table 4", "least squares of the full quadratic on the 23 runs as printed",
                  claims["eq13_coefficients"], rec, abs_tol=0.011)
    wrong = [t for t, a, b in zip(terms, claims["eq13_coefficients"], rec) if abs(a - b) > 0.011]
    eq13.update(stated=dict(zip(terms, claims["eq13_coefficients"])), recomputed=dict(zip(terms, rec)),
                note="" if not wrong else "; ".join(f"{t}: Table 4 gives {model.coef_[t]:.2f}, eq. (13) prints "
                                                    f"{claims['eq13_coefficients'][terms.index(t)]:g}" for t in wrong))
    out.append(eq13)
    center, step = np.array([0.43, 0.45, 0.095]), np.array([0.03, 0.05, 0.01])
    table = anova(X, y, center=center, step=step, factor_names=["A", "B", "C"])
    t5 = claims["table5"]
    rows = table.rows
    rec5 = {"model_ss": round(rows["model"]["ss"], 2), "residual_ss": round(rows["residual"]["ss"], 2),
            "lack_of_fit_ss": round(rows["lack_of_fit"]["ss"], 2), "lack_of_fit_f": round(rows["lack_of_fit"]["f"], 2),
            "lack_of_fit_p": round(rows["lack_of_fit"]["p"], 4), "pure_error_ss": round(rows["pure_error"]["ss"], 2),
            "r2": round(table.r2, 4)}
    agrees5 = all(abs(rec5[k] - t5[k]) <= (0.0051 if k in ("lack_of_fit_p", "r2") else 0.011) for k in t5)
    out.append({"what": "Table 5 ANOVA from Table 4", "formula": "partial SS in coded units, pure error from the centre runs",
                "stated": t5, "recomputed": rec5, "agrees": agrees5, "tolerance": "printed rounding", "note": ""})
    bounds = np.array(claims["eq14_bounds"])
    opt = optimize_surface(model, bounds, goal="minimize", starts=30, seed=0)
    at_stated = float(model.predict(np.array([claims["optimum"]]))[0])
    printed = dict(zip(terms, claims["eq13_coefficients"]))

    def eq13_printed(x):
        a, b, c = x
        return (printed["intercept"] + printed["A"] * a + printed["B"] * b + printed["C"] * c + printed["AB"] * a * b
                + printed["AC"] * a * c + printed["BC"] * b * c + printed["A2"] * a * a + printed["B2"] * b * b
                + printed["C2"] * c * c)
    from scipy.optimize import minimize
    starts = [bounds.mean(axis=1)] + [bounds[:, 0] + f * (bounds[:, 1] - bounds[:, 0]) for f in (0.1, 0.5, 0.9)]
    p_best = min((minimize(eq13_printed, x0, method="L-BFGS-B", bounds=bounds) for x0 in starts), key=lambda r: r.fun)
    out.append(_check("eq. (13)'s minimum inside eq. (14)'s bounds", "multi-start L-BFGS-B on eq. (13) from Table 4",
                      claims["optimum"], [round(v, 3) for v in opt["x"]], abs_tol=0.0051,
                      note=f"the minimum is delta = {opt['value']:.2f} % at {np.round(opt['x'], 3).tolist()}; at the "
                           f"reported optimum the refitted eq. (13) gives {at_stated:.2f} % (eq. (13) as printed, "
                           f"BC 459.99: minimum {p_best.fun:.2f} % at {np.round(p_best.x, 3).tolist()}, "
                           f"{eq13_printed(claims['optimum']):.2f} % at the reported optimum)"))
    return out


def _table3_check() -> dict:
    """Table 3's axial rows against the rotatable alpha 1.682 they claim."""
    t3 = paper_table("table3_factor_codes.csv", ["code", "A", "B", "C"])
    ax = t3[np.isclose(np.abs(t3[:, 0]), 1.682)]
    centre_row = t3[t3[:, 0] == 0][0, 1:]
    one = t3[t3[:, 0] == 1][0, 1:]
    steps_away = float(np.mean(np.abs(ax[:, 1:] - centre_row) / (one - centre_row)))
    return _check("Table 3: natural value of the axial code 1.682", "(x(1.682) - x(0)) / (x(1) - x(0))", 1.682,
                  round(steps_away, 3), abs_tol=0.01,
                  note="the axial rows sit two steps from the centre: as run, alpha = 2, not the rotatable 1.682")


def format_checks(checks: list[dict]) -> str:
    lines = []
    for c in checks:
        flag = "ok  " if c["agrees"] else "FLAG"
        lines.append(f"[{flag}] {c['what']}: stated {c['stated']}, recomputed {c['recomputed']} ({c['formula']})")
        if c["note"]:
            lines.append(f"       {c['note']}")
    return "\n".join(lines)
