"""Bean-bean calibration with the repose rig, the paper's way: steepest ascent -> CCD -> quadratic surface ->
optimum -> verification (the paper's section on bean-bean contact parameters, Tables 2-5, eqs. 13-14).

1. Steepest ascent (Table 2): ``steps`` equally spaced points from ``start`` to ``end`` in (restitution,
   static friction, rolling friction), each run ``ascent_repeats`` times (the same seeds at every step, so the
   steps differ by their parameters, not by their fills); delta = |angle - measured| / measured * 100.
2. The step with the least delta is the centre of a rotatable central composite design whose coded +-1 are the
   neighbouring steps (as the paper's Table 3) and whose axial points lie at +-1.682 steps. The paper's Table 3
   pairs the code +-1.682 with natural values two steps away (0.37/0.49 around 0.43 with steps of 0.03):
   its axial points were run at coded +-2 and its design was not rotatable as run (NOTES.md). Every CCD run has
   its own seed, so the replicated centre points give a pure error.
3. Two quadratic surfaces are fitted (rsm.QuadraticRSM, ANOVA like Design-Expert's): the paper's response
   delta (relative error, %) and the simulated angle itself. The delta surface is minimised inside the design's
   axial box (the paper's eq. 14); the angle surface is solved for angle = measured, and the whole set of
   combinations reaching it within the tolerance is reported, with the member nearest the design centre as
   the point answer (the sounder method: |error| has a kink at zero that a quadratic cannot follow, NOTES.md
   erratum 7).
4. Both answers are verified with ``verify_repeats`` fresh seeds.
"""
from __future__ import annotations

import math

import numpy as np

from beans import ContactPair, ContactParams
from calibration.experiment import experiment_bean, require
from calibration.paper import paper_data
from calibration.sweep import RunCache, RunSpec, _loaded_modules, run_sweep
from rigs import ReposeRig
from rsm import QuadraticRSM, anova, central_composite, optimize_surface, steepest_ascent_path, target_set, to_natural

FACTORS = ("bean_bean.restitution", "bean_bean.static_friction", "bean_bean.rolling_friction")
FACTOR_NAMES = ("A", "B", "C")
CCD_SEED0 = 100      # CCD runs use seeds 100, 101, ... (one each); ascent uses 0..; verification 1000..
VERIFY_SEED0 = 1000
OBSERVABLE = "repose_deg"

# Presets: "paper" is the bench protocol at full scale; "fast" keeps the tube and protocol but pours fewer beans
# and runs fewer repeats (see BENCHMARKS.md for how far its answers move from the full scale).
PRESETS = {
    "paper": {"repose": {}, "ascent_repeats": 1, "center_points": 9, "verify_repeats": 10},
    # 250 beans in the full 36 mm tube (3.7 bean lengths wide, so no plug); one run per step and 3 centre points
    # keep `reproduce --preset fast` under 15 minutes on 2 cores (12.6 min). 300 beans took 16.6 min; 50 solver
    # iterations, which a 1000-bean heap needs, took 17.3 min here, where 20 give the same angle on a heap this
    # shallow (BENCHMARKS.md).
    "fast": {"repose": {"n_seeds": 250, "solver_iterations": 20}, "ascent_repeats": 1, "center_points": 3,
             "verify_repeats": 2},
}


def _specs(rig, base: ContactParams, points, seeds) -> list[RunSpec]:
    """One spec per (point, seed) pair; ``seeds`` is a list per point."""
    out = []
    for i, (point, point_seeds) in enumerate(zip(points, seeds)):
        p = base.with_values(dict(zip(FACTORS, map(float, point)))).as_dict()
        for s in point_seeds:
            out.append(RunSpec(rig=rig.name, setup=rig.setup(), params=p, seed=int(s), point=i,
                               effect_modules=tuple(_loaded_modules())))
    return out


def _collect(specs, sweep, n_points):
    """Per point: list of successful angle values, and failure reasons."""
    values = [[] for _ in range(n_points)]
    failures = []
    for s, o in zip(specs, sweep.observations):
        if o["status"] == "ok":
            values[s.point].append(float(o["values"][OBSERVABLE]))
        else:
            failures.append({"point": s.point, "seed": s.seed, "reason": o["reason"]})
    return values, failures


def repeats_for_significance(f_model: float, df_model: int, df_resid: int, level: float = 0.05) -> int | None:
    """Repeats per design point that would make a model with this F significant, if the factors' effects are
    what the design saw: averaging r runs divides the scatter's variance by r, so the model's mean square
    becomes r (MS_model - MS_resid) + MS_resid and F_r = 1 + r (F - 1). None when F <= 1 (no effect seen above
    the scatter, nothing to scale). The residual df is kept as it is (conservative: more runs only add df)."""
    from scipy.stats import f as f_dist
    if not math.isfinite(f_model) or f_model <= 1.0:
        return None
    f_crit = float(f_dist.ppf(1.0 - level, df_model, df_resid))
    return max(2, math.ceil((f_crit - 1.0) / (f_model - 1.0)))


def _repeats_advice(table, preset: str) -> str:
    m, r = table.rows["model"], table.rows["residual"]
    n = repeats_for_significance(m["f"], m["df"], r["df"])
    bigger = preset != "paper"
    if n is None:
        return ("it sees no effect of the factors above the scatter: widen the design"
                + (", repeat each point, or use bigger heaps (--preset paper)" if bigger else " or repeat each point"))
    return (f"if the factors' effects are what this design saw, about {n} repeats per design point would make it "
            f"significant at 5 % (F grows as 1 + r (F - 1) with r repeats)"
            + ("; bigger heaps (--preset paper) scatter less" if bigger else ""))


def extrapolation_notes(optima: dict, centre, step, alpha: float) -> list[str]:
    """A note for each optimum beyond the design's sphere. The optimiser searches the box centre +- alpha steps
    (the paper's eq. 14 bounds), but a CCD's runs lie on or inside the sphere of coded radius alpha: a box
    corner is sqrt(3) alpha away, where the fitted surface rests on no run. 5 % slack keeps points on the
    sphere itself (the axial runs) from being flagged."""
    notes = []
    for label, x in optima.items():
        coded = (np.asarray(x, float) - np.asarray(centre, float)) / np.asarray(step, float)
        radius = float(np.linalg.norm(coded))
        if radius > alpha * 1.05:
            notes.append(f"the {label} optimum is at coded ({', '.join(f'{c:+.2f}' for c in coded)}), {radius:.2f} "
                         f"steps from the centre, beyond the design's radius alpha = {alpha:.3f}: the surface is "
                         "extrapolated there (no run lies that far out); only the verification runs say what the "
                         "model does at that point")
    return notes


def delta_pct(angle: float, measured: float) -> float:
    return abs(angle - measured) / measured * 100.0


def calibrate_bean(data: dict, steel: dict, *, cache: RunCache, preset: str = "fast", out_dir=None, jobs=None,
                   scheduler=None, progress=True, overrides: dict | None = None) -> dict:
    """Run the bean-bean calibration; return the JSON-ready result.

    steel : the bean-steel values (dotted keys), e.g. the ``params`` of ``calibrate steel``.
    overrides : {"repose": {...setup...}, "ascent_repeats": n, "center_points": n, "verify_repeats": n,
        "steps": n} on top of the preset (tests use tiny heaps).
    """
    if preset not in PRESETS:
        raise ValueError(f"preset = {preset!r}: must be one of {', '.join(PRESETS)}")
    cfg = {**PRESETS[preset], **(overrides or {})}
    cfg["repose"] = {**PRESETS[preset]["repose"], **(overrides or {}).get("repose", {})}
    bench = require(data, "bench.repose")
    measured = float(require(data, "bench.repose.repose_deg"))
    ref = paper_data()["reference"]
    sa = {**ref["steepest_ascent"], **data.get("calibration", {}).get("bean_bean", {}).get("steepest_ascent", {})}
    n_steps = int(cfg.get("steps", sa["steps"]))
    setup = {k: bench[k] for k in ("n_seeds", "cylinder_diameter_mm", "cylinder_height_mm", "lift_speed_mm_s")
             if k in bench}
    setup.update(cfg["repose"])
    rig = ReposeRig(bean=experiment_bean(data), **setup)
    steel_pair = ContactPair(float(steel["bean_steel.restitution"]), float(steel["bean_steel.static_friction"]),
                             float(steel["bean_steel.rolling_friction"]))
    base = ContactParams(bean_bean=ContactPair(0.5, 0.5, 0.05), bean_steel=steel_pair).with_values(
        {k: v for k, v in steel.items() if k.startswith("effects.")})

    def sweep(specs, name):
        return run_sweep(specs, cache=cache, jobs=jobs, scheduler=scheduler, progress=progress,
                         out_csv=None if out_dir is None else out_dir / f"runs-{name}.csv")

    # 1. Steepest ascent.
    path = steepest_ascent_path(sa["start"], sa["end"], n_steps)
    a_seeds = [list(range(cfg["ascent_repeats"]))] * n_steps
    a_specs = _specs(rig, base, path, a_seeds)
    a_vals, a_fail = _collect(a_specs, sweep(a_specs, "ascent"), n_steps)
    ascent = []
    for i, (point, vals) in enumerate(zip(path, a_vals)):
        mean = float(np.mean(vals)) if vals else float("nan")
        ascent.append({"step": i + 1, "params": dict(zip(FACTORS, point.tolist())), "angles_deg": vals,
                       "angle_deg": mean, "delta_pct": delta_pct(mean, measured) if vals else float("nan")})
    finite = [a for a in ascent if math.isfinite(a["delta_pct"])]
    if not finite:
        raise RuntimeError("every steepest-ascent run failed: " + "; ".join(f["reason"] for f in a_fail[:3]))
    best = min(finite, key=lambda a: a["delta_pct"])
    best_i = best["step"] - 1
    notes = []
    angles = [a["angle_deg"] for a in finite]
    if not (min(angles) <= measured <= max(angles)):
        notes.append(f"the measured {measured:g} deg lies outside every step's simulated angle "
                     f"({min(angles):.2f}-{max(angles):.2f} deg): the path does not bracket the bench; the CCD is "
                     f"centred on the nearest step ({best['step']}) and its optimum may sit on the design's edge")
    if best_i in (0, n_steps - 1):
        notes.append(f"the least error is at the path's end (step {best['step']}): the optimum may lie beyond the path")

    # 2. CCD around the best step, +-1 = neighbouring steps.
    step = (path[1] - path[0])
    centre = path[best_i]
    coded = central_composite(3, center_points=int(cfg["center_points"]))
    natural = to_natural(coded, centre, step)
    if np.any(natural[:, 0] <= 0) or np.any(natural[:, 0] > 1) or np.any(natural[:, 1:] < 0):
        raise RuntimeError(f"the CCD around step {best['step']} leaves the physical range (restitution in (0, 1], "
                           f"frictions >= 0): {natural.min(axis=0).round(4).tolist()} - "
                           f"{natural.max(axis=0).round(4).tolist()}; choose a path away from the bounds")
    c_seeds = [[CCD_SEED0 + i] for i in range(len(natural))]
    c_specs = _specs(rig, base, natural, c_seeds)
    c_vals, c_fail = _collect(c_specs, sweep(c_specs, "ccd"), len(natural))
    ok = [i for i, v in enumerate(c_vals) if v]
    if len(ok) <= 10:
        raise RuntimeError(f"only {len(ok)} of {len(natural)} CCD runs succeeded; a quadratic in 3 factors needs > 10")
    X = natural[ok]
    theta = np.array([c_vals[i][0] for i in ok])
    delta = np.array([delta_pct(t, measured) for t in theta])
    alpha = float(np.abs(coded).max())
    bounds = np.column_stack([centre - alpha * step, centre + alpha * step])
    fits = {}
    for name, y in (("delta_pct", delta), ("angle_deg", theta)):
        model = QuadraticRSM(factor_names=list(FACTOR_NAMES), coded_center=centre, coded_step=step).fit(X, y)
        table = anova(X, y, center=centre, step=step, factor_names=list(FACTOR_NAMES))
        fits[name] = {"model": model, "anova": table}

    # The CCD's replicated centre gives the run-to-run scatter, which says whether the ascent's choice of centre
    # was one: with one run per step, steps whose errors differ by less than the scatter of a difference of two
    # runs (1.96 * sqrt(2) * sd) are indistinguishable, and the centre could as well have been any of them.
    centre_rows = [i for i in ok if np.all(coded[i] == 0)]
    if len(centre_rows) >= 2:
        sd = float(np.std([c_vals[i][0] for i in centre_rows], ddof=1))
        margin = 1.96 * math.sqrt(2.0) * sd / math.sqrt(cfg["ascent_repeats"])
        err = abs(best["angle_deg"] - measured)
        rivals = [a["step"] for a in finite if a is not best and abs(a["angle_deg"] - measured) - err < margin]
        if rivals:
            notes.append(f"the best ascent step ({best['step']}, {best['angle_deg']:.2f} deg) is not distinguishable "
                         f"from step(s) {', '.join(map(str, rivals))}: their errors differ by less than "
                         f"{margin:.2f} deg, the 95 % scatter of a difference of two runs (centre-point sd "
                         f"{sd:.2f} deg); the CCD's centre is a draw among them (more ascent repeats would settle it)")

    for name, f in fits.items():
        model_row = f["anova"].rows["model"]
        if model_row["p"] is not None and model_row["p"] > 0.05:
            notes.append(f"the quadratic {name} model is not significant (F {model_row['f']:.2f}, p {model_row['p']:.3f}; "
                         f"adjusted R² {f['anova'].r2_adj:.2f}): the CCD's responses are within the run-to-run scatter, "
                         f"so its optimum is not a calibration; {_repeats_advice(f['anova'], preset)}")

    # 3. Optima.
    opt_delta = optimize_surface(fits["delta_pct"]["model"], bounds, goal="minimize", starts=20, seed=0)
    tol = 0.25  # deg: a quarter degree, below the bench's own repeatability of the angle
    tset = target_set(fits["angle_deg"]["model"], bounds, measured, tol, points_per_axis=25)
    if tset["points"]:
        pts = np.array(tset["points"])
        nearest = pts[int(np.argmin((((pts - centre) / step) ** 2).sum(axis=1)))]
        opt_angle = {"x": nearest.tolist(), "value": float(fits["angle_deg"]["model"].predict(nearest[None])[0]),
                     "status": "ok"}
    else:
        closest = optimize_surface(fits["angle_deg"]["model"], bounds, goal="target", target=measured, seed=0)
        opt_angle = {"x": closest["x"], "value": closest["value"], "status": "outside",
                     "message": f"the angle surface does not reach {measured:g} deg inside the design; the "
                                f"closest is {closest['value']:.2f} deg"}
        notes.append(opt_angle["message"])

    notes += extrapolation_notes({"delta surface": opt_delta["x"], "angle surface": opt_angle["x"]},
                                 centre, step, alpha)

    # 4. Verification of both answers.
    v_seeds = [list(range(VERIFY_SEED0, VERIFY_SEED0 + int(cfg["verify_repeats"])))] * 2
    v_specs = _specs(rig, base, [opt_delta["x"], opt_angle["x"]], v_seeds)
    v_vals, v_fail = _collect(v_specs, sweep(v_specs, "verify"), 2)
    verification = {}
    for name, x, vals in (("delta_surface", opt_delta["x"], v_vals[0]), ("angle_surface", opt_angle["x"], v_vals[1])):
        mean = float(np.mean(vals)) if vals else float("nan")
        verification[name] = {"params": dict(zip(FACTORS, map(float, x))), "angles_deg": vals, "mean_deg": mean,
                              "std_deg": float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0,
                              "measured_deg": measured,
                              "relative_error": abs(mean - measured) / measured if vals else float("nan")}
    for name, v, x in (("delta_surface", verification["delta_surface"], opt_delta["x"]),
                       ("angle_surface", verification["angle_surface"], opt_angle["x"])):
        pred, se = fits["angle_deg"]["model"].predict_with_se(np.array([x]))
        sd = v["std_deg"] if v["std_deg"] > 0 else float("nan")
        v["predicted_deg"], v["predicted_se_deg"] = float(pred[0]), float(se[0])
        spread = math.hypot(float(se[0]), sd / math.sqrt(max(len(v["angles_deg"]), 1))) if math.isfinite(sd) else float(se[0])
        if v["angles_deg"] and abs(v["mean_deg"] - pred[0]) > 2 * spread:
            notes.append(f"{name.replace('_', ' ')} optimum: the verification ({v['mean_deg']:.2f} deg) is more than two "
                         f"standard errors from the surface's prediction ({pred[0]:.2f} ± {se[0]:.2f} deg)")
    chosen = verification["angle_surface"] if opt_angle["status"] == "ok" else verification["delta_surface"]
    result = {
        "preset": preset, "measured_deg": measured, "setup": rig.setup(), "steel": dict(steel),
        "ascent": ascent, "best_step": best["step"],
        "ccd": {"center": centre.tolist(), "step": step.tolist(), "alpha": alpha, "bounds": bounds.tolist(),
                "runs": [{"run": i + 1, "coded": coded[i].tolist(), "params": dict(zip(FACTORS, natural[i].tolist())),
                          "seed": c_seeds[i][0], "angle_deg": c_vals[i][0] if c_vals[i] else None,
                          "delta_pct": delta_pct(c_vals[i][0], measured) if c_vals[i] else None}
                         for i in range(len(natural))]},
        "fits": {name: {"coefficients": f["model"].coef_, "coefficients_coded": f["model"].coef_coded_,
                        "equation": f["model"].equation(), "anova": f["anova"].as_dict()}
                 for name, f in fits.items()},
        "optimum_delta_surface": {"x": opt_delta["x"], "predicted_delta_pct": opt_delta["value"]},
        "optimum_angle_surface": {**opt_angle, "tolerance_deg": tol, "target_set_size": len(tset["points"]),
                                  "target_set": tset["points"][:2000]},
        "verification": verification,
        "params": {**dict(steel), **chosen["params"]},
        "failures": a_fail + c_fail + v_fail, "notes": notes,
    }
    result["_models"] = {name: f["model"] for name, f in fits.items()}  # for figures; dropped before JSON
    return result
