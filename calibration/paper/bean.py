"""Bean-bean calibration with the repose rig, the paper's way: steepest ascent -> CCD -> quadratic surface ->
optimum -> verification (the paper's section on bean-bean contact parameters, Tables 2-5, eqs. 13-14).

1. Steepest ascent (Table 2): ``steps`` equally spaced points from ``start`` to ``end`` in (restitution,
   static friction, rolling friction), each run ``ascent_repeats`` times (the same seeds at every step, so the
   steps differ by their parameters, not by their fills); delta = |angle - measured| / measured * 100.
2. The step with the least delta is the centre of a rotatable central composite design whose coded +-1 are the
   neighbouring steps (as the paper's Table 3) and whose axial points lie at +-1.682 steps. The paper's Table 3
   pairs the code +-1.682 with natural values two steps away (0.37/0.49 around 0.43 with steps of 0.03):
   its axial points were run at coded +-2 and its design was not rotatable as run (docs/paper-notes.md). Every CCD run has
   its own seed, so the replicated centre points give a pure error.
3. Two quadratic surfaces are fitted (rsm.QuadraticRSM, ANOVA like Design-Expert's): the paper's response
   delta (relative error, %) and the simulated angle itself. The delta surface is minimised inside the design's
   axial box (the paper's eq. 14); the angle surface is solved for angle = measured, and the whole set of
   combinations reaching it within the tolerance is reported, with the member nearest the design centre as
   the point answer (the sounder method: |error| has a kink at zero that a quadratic cannot follow, docs/paper-notes.md
   erratum 7).
4. Both answers are verified with ``verify_repeats`` fresh seeds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from beans import ContactParams
from calibration.bean_bean.presets import PRESETS, not_a_calibration_note
from calibration.bean_bean.problem import FACTOR_NAMES, FACTORS, OBSERVABLE
from calibration.data.experiment import Experiment
from calibration.data.paper import paper_data
from calibration.data.params import bean_bean_base, steel_values
from calibration.data.seeds import CCD_RETRIES, ascent_seed, bean_verification_seed, ccd_seed
from calibration.data.setups import build_rig
from calibration.errors import CalibrationFailure, InputError
from calibration.run.runner import Runner, RunSpec
from calibration.stats.rules import Z_95, summarize
from calibration.stats.verification import Verification
from rigs.contract import package_version
from rsm import (
    QuadraticRSM,
    anova,
    central_composite,
    optimize_surface,
    repeats_for_significance,
    steepest_ascent_path,
    target_set,
    to_natural,
)

TARGET_TOLERANCE_DEG = 0.25  # a quarter degree, below the bench's own repeatability of the angle



@dataclass(frozen=True)
class BeanCalibration:
    """The bean-bean calibration: every stage's runs and answers. ``models`` holds the fitted surfaces
    (QuadraticRSM, for figures); ``to_dict()`` is the JSON form without them."""

    preset: str
    measured_deg: float
    setup: dict
    steel: dict
    ascent: list
    best_step: int
    ccd: dict
    fits: dict
    optimum_delta_surface: dict
    optimum_angle_surface: dict
    verification: dict
    params: dict
    failures: list
    notes: list
    models: dict = field(default_factory=dict, repr=False, compare=False)
    version: str = field(default_factory=package_version)

    @property
    def chosen(self) -> Verification:
        """The verification of the answer reported: the angle surface's, unless it never reached the bench."""
        return self.verification["angle_surface" if self.optimum_angle_surface["status"] == "ok" else "delta_surface"]

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("preset", "measured_deg", "setup", "steel", "ascent", "best_step", "ccd",
                                             "fits", "optimum_delta_surface", "optimum_angle_surface",
                                             "verification", "params", "failures", "notes", "version")}
        out["verification"] = {name: _verification_dict(v) for name, v in self.verification.items()}
        return out

    def save(self, folder, experiment: str = "") -> dict:
        """bean-calibration.json, the ascent and the surface figures in ``folder``; returns what the JSON holds."""
        from calibration.data.jsonio import write_json
        from calibration.paper.figures import bean_figures
        public = {**self.to_dict(), "figures": bean_figures(self, Path(folder)), "experiment": experiment}
        write_json(Path(folder) / "bean-calibration.json", public)
        return public


def _verification_dict(v: Verification) -> dict:
    """A verification's JSON form with the names this method has always used beside the shared ones (angles_deg,
    mean_deg, std_deg: 0 for one run, measured_deg, predicted_deg, predicted_se_deg)."""
    mean = v.mean if v.mean is not None else float("nan")
    return {"params": dict(v.params), "angles_deg": list(v.values), "mean_deg": mean, "std_deg": v.sd or 0.0,
            "measured_deg": v.bench, "relative_error": v.relative_error, "predicted_deg": v.predicted[0],
            "predicted_se_deg": v.predicted[1], **{k: x for k, x in v.to_dict().items() if k not in ("params",)}}


def _specs(rig, base: ContactParams, points, seeds) -> list[RunSpec]:
    """One spec per (point, seed) pair; ``seeds`` is a list per point."""
    return [RunSpec.of(rig, base.with_values(dict(zip(FACTORS, map(float, point)))), s, point=i)
            for i, (point, point_seeds) in enumerate(zip(points, seeds)) for s in point_seeds]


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


def calibrate_bean(experiment: Experiment, steel: dict | ContactParams, runner: Runner, *, preset: str = "paper", out_dir=None,
                   overrides: dict | None = None) -> BeanCalibration:
    """Run the bean-bean calibration.

    steel : the bean-steel values: dotted keys (e.g. the ``params`` of ``calibrate steel``) or ``ContactParams``.
    overrides : {"repose": {...setup...}, "ascent_repeats": n, "center_points": n, "verify_repeats": n,
        "steps": n} on top of the preset (tests use tiny heaps).
    """
    if preset not in PRESETS:
        raise InputError(f"preset = {preset!r}: must be one of {', '.join(PRESETS)}")
    cfg = {**PRESETS[preset], **(overrides or {})}
    cfg["repose"] = {**PRESETS[preset]["repose"], **(overrides or {}).get("repose", {})}
    sa = {**paper_data()["reference"]["steepest_ascent"], **experiment.calibration_settings("bean_bean").get(
        "steepest_ascent", {})}
    try:
        rig = build_rig("repose", {**experiment.repose_setup(), **cfg["repose"]}, bean=experiment.bean)
    except ValueError as exc:
        raise InputError(f"{experiment.source}: [bench.repose]: {exc}") from None
    measured = experiment.bench_value(rig, OBSERVABLE)
    steel = steel_values(steel)
    base = bean_bean_base(steel)

    def run(specs, name):
        return runner.run(specs, out_csv=None if out_dir is None else out_dir / f"runs-{name}.csv",
                          label=f"repose {name}")

    notes: list[str] = not_a_calibration_note(preset, rig.n_seeds)
    path = steepest_ascent_path(sa["start"], sa["end"], int(cfg.get("steps", sa["steps"])))
    ascent, best, a_fail = _ascent(rig, base, path, int(cfg["ascent_repeats"]), measured, run, notes)
    step, centre = path[1] - path[0], path[best["step"] - 1]
    design = _ccd(rig, base, centre, step, int(cfg["center_points"]), best, measured, run)
    _ascent_rivals(design, ascent, best, measured, int(cfg["ascent_repeats"]), notes)
    fits = _surfaces(design, centre, step, measured, preset, notes)
    opt_delta, opt_angle, tset = _optima(fits, design["bounds"], centre, step, design["alpha"], measured, notes)
    verification, v_fail = _verify(rig, base, fits, opt_delta["x"], opt_angle["x"], int(cfg["verify_repeats"]),
                                   measured, run, notes)
    chosen = verification["angle_surface"] if opt_angle["status"] == "ok" else verification["delta_surface"]
    coded, natural, values = design["coded"], design["natural"], design["values"]
    return BeanCalibration(
        preset=preset, measured_deg=measured, setup=rig.setup(), steel=dict(steel), ascent=ascent,
        best_step=best["step"],
        ccd={"center": centre.tolist(), "step": step.tolist(), "alpha": design["alpha"],
             "bounds": design["bounds"].tolist(),
             "runs": [{"run": i + 1, "coded": coded[i].tolist(), "params": dict(zip(FACTORS, natural[i].tolist())),
                       "seed": design["seeds"][i], "angle_deg": values[i][0] if values[i] else None,
                       "delta_pct": delta_pct(values[i][0], measured) if values[i] else None}
                      for i in range(len(natural))]},
        fits={name: {"coefficients": f["model"].coef_, "coefficients_coded": f["model"].coef_coded_,
                     "equation": f["model"].equation(), "anova": f["anova"].to_dict()} for name, f in fits.items()},
        optimum_delta_surface={"x": opt_delta["x"], "predicted_delta_pct": opt_delta["value"]},
        optimum_angle_surface={**opt_angle, "tolerance_deg": TARGET_TOLERANCE_DEG,
                               "target_set_size": len(tset["points"]), "target_set": tset["points"][:2000]},
        verification=verification, params={**dict(steel), **chosen.params},
        failures=a_fail + design["failures"] + v_fail, notes=notes,
        models={name: f["model"] for name, f in fits.items()})


def _ascent(rig, base, path, repeats, measured, run, notes):
    """1. Steepest ascent (Table 2): the same seeds at every step, so steps differ by their parameters only."""
    specs = _specs(rig, base, path, [[ascent_seed(r) for r in range(repeats)]] * len(path))
    runs = run(specs, "ascent")
    ascent = []
    for i, point in enumerate(path):
        vals = runs.values(i, OBSERVABLE)
        mean = float(np.mean(vals)) if vals else float("nan")
        ascent.append({"step": i + 1, "params": dict(zip(FACTORS, point.tolist())), "angles_deg": vals,
                       "angle_deg": mean, "delta_pct": delta_pct(mean, measured) if vals else float("nan")})
    finite = [a for a in ascent if math.isfinite(a["delta_pct"])]
    if not finite:
        raise CalibrationFailure("every steepest-ascent run failed: "
                                 + "; ".join(f["reason"] for f in runs.failures()[:3]))
    best = min(finite, key=lambda a: a["delta_pct"])
    angles = [a["angle_deg"] for a in finite]
    if not (min(angles) <= measured <= max(angles)):
        notes.append(f"the measured {measured:g} deg lies outside every step's simulated angle "
                     f"({min(angles):.2f}-{max(angles):.2f} deg): the path does not bracket the bench; the CCD is "
                     f"centred on the nearest step ({best['step']}) and its optimum may sit on the design's edge")
    if best["step"] in (1, len(path)):
        notes.append(f"the least error is at the path's end (step {best['step']}): the optimum may lie beyond the path")
    return ascent, best, runs.failures()


def _ccd(rig, base, centre, step, center_points, best, measured, run) -> dict:
    """2. A rotatable CCD around the best step, coded +-1 = the neighbouring steps; one seed per run."""
    coded = central_composite(3, center_points=center_points)
    natural = to_natural(coded, centre, step)
    if np.any(natural[:, 0] <= 0) or np.any(natural[:, 0] > 1) or np.any(natural[:, 1:] < 0):
        raise CalibrationFailure(
            f"the CCD around step {best['step']} leaves the physical range (restitution in (0, 1], frictions >= 0): "
            f"{natural.min(axis=0).round(4).tolist()} - {natural.max(axis=0).round(4).tolist()}; choose a path away "
            "from the bounds")
    seeds = [ccd_seed(i) for i in range(len(natural))]
    runs = run(_specs(rig, base, natural, [[s] for s in seeds]), "ccd")
    values = [runs.values(i, OBSERVABLE) for i in range(len(natural))]
    failures = runs.failures()
    # A failed run leaves a hole in the design, and holes can make terms inestimable (both axial runs of a factor
    # gone: its square is aliased). Each failed point is run again with a fresh seed, twice at most; the failure
    # stays on record.
    for attempt in range(1, CCD_RETRIES + 1):
        missing = [i for i, v in enumerate(values) if not v]
        if not missing:
            break
        retry_seeds = [ccd_seed(i, attempt) for i in missing]
        retry = run(_specs(rig, base, natural[missing], [[s] for s in retry_seeds]), f"ccd-retry{attempt}")
        for j, i in enumerate(missing):
            values[i], seeds[i] = retry.values(j, OBSERVABLE), retry_seeds[j]
        failures += [{**f, "point": missing[f["point"]]} for f in retry.failures()]
    ok = [i for i, v in enumerate(values) if v]
    if len(ok) <= 10:
        raise CalibrationFailure(f"only {len(ok)} of {len(natural)} CCD runs succeeded; a quadratic in 3 factors "
                                 "needs > 10")
    alpha = float(np.abs(coded).max())
    return {"coded": coded, "natural": natural, "values": values, "ok": ok, "alpha": alpha, "seeds": seeds,
            "bounds": np.column_stack([centre - alpha * step, centre + alpha * step]), "failures": failures}


def _ascent_rivals(design, ascent, best, measured, ascent_repeats, notes) -> None:
    """The CCD's replicated centre gives the run-to-run scatter, which says whether the ascent's choice of centre
    was one: with one run per step, steps whose errors differ by less than the scatter of a difference of two
    runs (1.96 * sqrt(2) * sd) are indistinguishable, and the centre could as well have been any of them."""
    centre_rows = [i for i in design["ok"] if np.all(design["coded"][i] == 0)]
    if len(centre_rows) < 2:
        return
    sd = summarize([design["values"][i][0] for i in centre_rows]).sd
    margin = Z_95 * math.sqrt(2.0) * sd / math.sqrt(ascent_repeats)
    err = abs(best["angle_deg"] - measured)
    finite = [a for a in ascent if math.isfinite(a["delta_pct"])]
    rivals = [a["step"] for a in finite if a is not best and abs(a["angle_deg"] - measured) - err < margin]
    if rivals:
        notes.append(f"the best ascent step ({best['step']}, {best['angle_deg']:.2f} deg) is not distinguishable "
                     f"from step(s) {', '.join(map(str, rivals))}: their errors differ by less than "
                     f"{margin:.2f} deg, the 95 % scatter of a difference of two runs (centre-point sd "
                     f"{sd:.2f} deg); the CCD's centre is a draw among them (more ascent repeats would settle it)")


def _surfaces(design, centre, step, measured, preset, notes) -> dict:
    """3. Quadratic surfaces of delta (the paper's response) and of the angle itself, with their ANOVA."""
    X = design["natural"][design["ok"]]
    theta = np.array([design["values"][i][0] for i in design["ok"]])
    delta = np.array([delta_pct(t, measured) for t in theta])
    fits = {}
    for name, y in (("delta_pct", delta), ("angle_deg", theta)):
        try:
            table = anova(X, y, center=centre, step=step, factor_names=list(FACTOR_NAMES))
        except ValueError as exc:  # runs that failed even when repeated left the design unable to fit the terms
            raise CalibrationFailure(f"the CCD's successful runs ({len(X)} of {len(design['natural'])}) cannot fit "
                                     f"the {name} surface: {exc}") from None
        model = QuadraticRSM(factor_names=list(FACTOR_NAMES), coded_center=centre, coded_step=step).fit(X, y)
        fits[name] = {"model": model, "anova": table}
        model_row = table.rows["model"]
        if model_row["p"] is not None and model_row["p"] > 0.05:
            notes.append(f"the quadratic {name} model is not significant (F {model_row['f']:.2f}, p {model_row['p']:.3f}; "
                         f"adjusted R² {table.r2_adj:.2f}): the CCD's responses are within the run-to-run scatter, "
                         f"so its optimum is not a calibration; {_repeats_advice(table, preset)}")
    return fits


def _optima(fits, bounds, centre, step, alpha, measured, notes):
    """4. The delta surface's minimum in the axial box (eq. 14) and the angle surface's set reaching the bench,
    with the member nearest the design centre as the point answer."""
    opt_delta = optimize_surface(fits["delta_pct"]["model"], bounds, goal="minimize", starts=20, seed=0)
    angle_model = fits["angle_deg"]["model"]
    tset = target_set(angle_model, bounds, measured, TARGET_TOLERANCE_DEG, points_per_axis=25)
    if tset["points"]:
        pts = np.array(tset["points"])
        nearest = pts[int(np.argmin((((pts - centre) / step) ** 2).sum(axis=1)))]
        opt_angle = {"x": nearest.tolist(), "value": float(angle_model.predict(nearest[None])[0]), "status": "ok"}
    else:
        closest = optimize_surface(angle_model, bounds, goal="target", target=measured, seed=0)
        opt_angle = {"x": closest["x"], "value": closest["value"], "status": "outside",
                     "message": f"the angle surface does not reach {measured:g} deg inside the design; the "
                                f"closest is {closest['value']:.2f} deg"}
        notes.append(opt_angle["message"])
    notes += extrapolation_notes({"delta surface": opt_delta["x"], "angle surface": opt_angle["x"]},
                                 centre, step, alpha)
    return opt_delta, opt_angle, tset


def _verify(rig, base, fits, x_delta, x_angle, repeats, measured, run, notes):
    """5. Both answers run with fresh seeds and compared with the angle surface's prediction."""
    seeds = [[bean_verification_seed(r) for r in range(repeats)]] * 2
    runs = run(_specs(rig, base, [x_delta, x_angle], seeds), "verify")
    verification = {}
    for i, (name, x) in enumerate((("delta_surface", x_delta), ("angle_surface", x_angle))):
        vals = runs.values(i, OBSERVABLE)
        pred, se = fits["angle_deg"]["model"].predict_with_se(np.array([x]))
        v = Verification(measured, tuple(vals), tuple(seeds[i]), dict(zip(FACTORS, map(float, x))), OBSERVABLE,
                         predicted=(float(pred[0]), float(se[0])))
        mean = float(np.mean(vals)) if vals else float("nan")
        sd = v.sd if v.sd else float("nan")   # no scatter seen (one run, or all alike): the surface's se alone
        spread = math.hypot(float(se[0]), sd / math.sqrt(max(len(vals), 1))) if math.isfinite(sd) else float(se[0])
        if vals and abs(mean - pred[0]) > 2 * spread:
            notes.append(f"{name.replace('_', ' ')} optimum: the verification ({mean:.2f} deg) is more than two "
                         f"standard errors from the surface's prediction ({pred[0]:.2f} ± {se[0]:.2f} deg)")
        verification[name] = v
    return verification, runs.failures()
