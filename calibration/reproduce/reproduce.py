"""`beancal reproduce`: the paper's whole method end to end on one experiment.

The default (``method="check"``) does only what a 15-minute run can do for real: the bean-steel calibration
(drop, slide, roll; single factor; verifications with their 95 % CI), the reanalysis of the paper's own Table 4
(Table 5 and eq. (13) recomputed, the errata flagged: ``paper_checks``) and a check of the paper's bean-bean answer
at full scale (a few 1000-bean heaps at its values: ``check_bean_bean``). ``method="paper"`` adds the paper's
bean-bean calibration (steepest ascent, CCD, quadratic surfaces, optimum, verification), ``"waves"`` history
matching; both take hours at full scale. The report folder: reproduce.json, CSVs of every run, PNG figures and a
Markdown report (render.py beside it).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from beans.atomic import write_atomically
from calibration.bean_bean.presets import PRESETS
from calibration.bean_bean.problem import FACTORS
from calibration.data.experiment import Experiment
from calibration.data.jsonio import dumps
from calibration.data.limits import MAX_CHECK_HEAPS
from calibration.data.paper import paper_data, paper_table2
from calibration.errors import InputError
from calibration.paper.bean import BeanCalibration, calibrate_bean
from calibration.paper.bean_check import BeanBeanCheck, check_bean_bean
from calibration.paper.checks import paper_checks
from calibration.paper.steel import SteelCalibration, calibrate_steel
from calibration.run.runner import Runner
from calibration.waves.calibrate import WavesCalibration, calibrate_bean_waves
from rigs.contract import package_version

# What the bean-bean half of a reproduction does: check the paper's values at full scale (the default, ~11 min on
# 2 cores), or calibrate them the paper's way or by history matching (hours at full scale).
METHODS = ("check", "paper", "waves")
# Heaps in the default check: 4 x 1000 beans is two rounds of ~5.4 min on 2 cores and pins the mean to +-2.6 deg
# (t quantile 3.18 x sd 1.65 / 2), enough to tell whether the paper's values reproduce the bench in this model.
DEFAULT_CHECK_HEAPS = 4
# Measured wall times of the full bean-bean calibrations on 2 cores (docs/runs-and-speed.md, docs/waves.md), for the report's pointers.
FULL_SCALE_WALL = {"paper": "4 h 21 min for 50 heaps", "waves": "78-93 min for 27-33 heaps (~33 min on 8 Dask workers)"}


@dataclass(frozen=True)
class Reproduction:
    """The paper's method end to end: the steel calibration, the bean-bean check or calibration, the side-by-side
    table, the paper check, the figures."""

    method: str            # METHODS: what the bean-bean half did
    preset: str            # the bean-bean calibration's scale (PRESETS; unused by the check, always full scale)
    experiment: str
    out: str
    jobs: int | None
    steel: SteelCalibration
    bean: BeanCalibration | WavesCalibration | None   # None for the check
    figures: list
    side_by_side: list
    paper_check: list
    wall_s: float
    version: str = field(default_factory=package_version)
    bean_bean_check: BeanBeanCheck | None = None   # full-scale heaps at the paper's values

    @property
    def params(self) -> dict:
        """A whole parameter set: the calibrated bean-steel values, and the bean-bean values calibrated here or,
        after a check, the paper's (``params_source`` says which)."""
        if self.bean is not None:
            return {**self.steel.params, **{k: self.bean.params[k] for k in FACTORS}}
        return {**self.steel.params, **dict(self.bean_bean_check.verification.params)}

    @property
    def params_source(self) -> dict:
        how = ("single factor" if len(self.steel.passes) <= 1 else
               f"single factor, solved again as a whole set: {len(self.steel.passes)} passes")
        steel = {k: f"calibrated here (bean-steel, {how})" for k in self.steel.params}
        if self.bean is not None:
            return {**steel, **{k: f"calibrated here ({self.method}, {self.preset} preset)" for k in FACTORS}}
        heaps = f"{self.bean_bean_check.n_seeds}-bean heaps"
        return {**steel, **{k: f"the paper's value, checked here on {heaps} (not calibrated)" for k in FACTORS}}

    @property
    def verification(self) -> dict:
        """Per rig: the bench value, the model's verification runs (mean, sd, n, 95 % CI) and the relative error;
        the repose entry is the bean-bean calibration's verified point, or the check's heaps."""
        repose = self.bean.chosen if self.bean is not None else self.bean_bean_check.verification
        # A bean-steel test's entry is the final set re-run on it (the set as a whole, not the step's own settings).
        steel = ([(c.rig, c.verification, c.failed) for c in self.steel.passes[-1].checks] if self.steel.passes
                 else [(s.rig, s.verification, s.verdict == "failed") for s in self.steel.steps])
        out = {}
        for rig, v, failed in [*steel, ("repose", repose, None)]:
            # One Verification type for every step, both bean-bean methods and the check: the same keys everywhere.
            out[rig] = {"observable": v.observable, "measured": v.bench, "simulated": v.mean, "bench": v.bench,
                        "mean": v.mean, "sd": v.sd, "n": v.n, "ci95": None if v.ci95 is None else list(v.ci95),
                        "relative_error": v.relative_error, "failed": failed}
        return out

    def to_dict(self) -> dict:
        return {"method": self.method, "preset": self.preset, "version": self.version, "experiment": self.experiment,
                "out": self.out, "jobs": self.jobs, "params": self.params, "params_source": self.params_source,
                "verification": self.verification,
                "steel": self.steel.to_dict(), "warnings": self.steel.warnings(),
                "bean": None if self.bean is None else self.bean.to_dict(),
                "figures": self.figures, "side_by_side": self.side_by_side, "paper_check": self.paper_check,
                "full_scale_wall": FULL_SCALE_WALL, "wall_s": self.wall_s,
                **({} if self.bean_bean_check is None else {"bean_bean_check": self.bean_bean_check.to_dict()})}


def side_by_side(steel: dict, bean: dict | None, check: dict | None = None) -> list[dict]:
    """Rows (quantity, paper, ours, difference) of every number the paper reports that we recompute: the steel
    steps, then the bean-bean calibration's (``bean``: a BeanCalibration's or WavesCalibration's dict) or the
    full-scale check's (``check``: a BeanBeanCheck's dict)."""
    ref = paper_data()["reference"]
    rows = []
    row = _row_adder(rows)
    _steel_rows(row, steel, ref)
    if bean is not None and bean.get("method") == "waves":
        _waves_rows(row, rows, bean, ref)
    elif bean is not None:
        _paper_method_rows(row, bean, ref)
    if check is not None:
        _check_rows(row, check, ref)
    return rows


def _paper_method_rows(row, bean: dict, ref: dict) -> None:
    """The ascent against Table 2, the CCD's ANOVA against Table 5, both optima and their verifications."""
    t2 = paper_table2()
    for a, p in zip(bean["ascent"], t2):
        row(f"steepest ascent step {a['step']} angle", p["angle_deg"], a["angle_deg"], "deg", rel=False)
    sa = ref["steepest_ascent"]
    row("steepest ascent: best step", sa["best_step"], bean["best_step"], rel=False)
    an = bean["fits"]["delta_pct"]["anova"]
    table5 = paper_data()["paper_claims"]["table5"]
    row("CCD delta model R²", table5["r2"], an["r2"], rel=False)
    # The two sums of squares behind R²: how much the factors move delta, and how much replicated centre points
    # scatter (the pure error; the paper's 1.89 over 8 df is a centre-point sd of 0.49 % in delta, ~0.15 deg).
    row("CCD delta model SS (9 df)", table5["model_ss"], an["anova"]["model"]["ss"], rel=False)
    if "pure_error" in an["anova"]:
        row("CCD delta pure-error SS (centre points)", table5["pure_error_ss"],
            an["anova"]["pure_error"]["ss"], rel=False)
    if "lack_of_fit" in an["anova"]:
        row("CCD delta model lack-of-fit p", table5["lack_of_fit_p"], an["anova"]["lack_of_fit"]["p"], rel=False)
    bb = ref["bean_bean"]
    for key, name in zip(FACTORS, ("restitution", "static_friction", "rolling_friction")):
        row(f"bean-bean {name.replace('_', ' ')} (delta surface, the paper's method)", bb[name],
            bean["verification"]["delta_surface"]["params"][key])
        row(f"bean-bean {name.replace('_', ' ')} (angle surface = 31.28 deg)", bb[name],
            bean["verification"]["angle_surface"]["params"][key])
    for which in ("delta_surface", "angle_surface"):
        v = bean["verification"][which]
        row(f"verification angle ({which.replace('_', ' ')})", bb["simulated_repose_deg"], v["mean_deg"], "deg", rel=False)
        row(f"verification error ({which.replace('_', ' ')})", 100 * bb["relative_error"], 100 * v["relative_error"], "%",
            rel=False)


def _row_adder(rows: list):
    def row(what, paper, ours, unit="", rel=True):
        diff = None
        if isinstance(paper, (int, float)) and isinstance(ours, (int, float)) and math.isfinite(ours):
            diff = (ours - paper) / paper if rel and paper else ours - paper
        rows.append({"quantity": what, "paper": paper, "ours": ours, "unit": unit,
                     "difference": diff, "difference_kind": "relative" if rel else "absolute"})
    return row


def _steel_rows(row, steel: dict, ref: dict) -> None:
    for s in steel["steps"]:
        short = s["param"].split(".")[1]
        p = ref["bean_steel"][short]
        ci = s.get("ci95")
        interval = f" (95 % CI {ci[0]:.4g}-{ci[1]:.4g})" if ci and None not in ci else ""
        row(f"bean-steel {short.replace('_', ' ')}{interval}", p["value"],
            s["value"] if s["value"] is not None else s["value_used"])
        sequential = steel.get("sequential", {}).get(s["param"])
        if len(steel.get("passes", [])) > 1 and sequential is not None:
            row("  the paper's sequential answer (its assumptions as stated)", p["value"], sequential)
        row(f"  response curve R² ({s['rig']} test)", p["r2"], s["r2"], rel=False)
        v = s.get("verification") or {}
        ci = v.get("ci95")
        spread = f" (n {v.get('n')}, 95 % CI {ci[0]:.4g}-{ci[1]:.4g})" if ci else ""
        row(f"  verification error vs {s['measured']:g}{spread}", 100 * p["relative_error"],
            100 * s["relative_error"], "%", rel=False)


def _check_rows(row, check: dict, ref: dict) -> None:
    bb = ref["bean_bean"]
    ci = check["ci95"]
    spread = f"n {check['n']}, 95 % CI {ci[0]:.2f}-{ci[1]:.2f}" if ci else f"n {check['n']}, no CI from one heap"
    row(f"repose angle at the paper's bean-bean values ({spread})",
        bb["simulated_repose_deg"], check["mean"], "deg", rel=False)
    row(f"  error vs the bench's {check['bench']:g} deg", 100 * bb["relative_error"], 100 * check["relative_error"],
        "%", rel=False)


def _waves_rows(row, rows: list, bean: dict, ref: dict) -> None:
    """The waves' answer beside the paper's: the point, whether the paper's values lie in the set's ranges, the
    verification; the heaps each method ran."""
    bb = ref["bean_bean"]
    for key, name in zip(FACTORS, ("restitution", "static_friction", "rolling_friction")):
        lo, hi = bean["set"]["ranges"].get(key, [None, None])
        row(f"bean-bean {name.replace('_', ' ')} (waves: point in the set)", bb[name], bean["params"][key])
        if lo is not None:
            rows.append({"quantity": f"  not ruled out: {lo:.3g}-{hi:.3g}; the paper's value inside",
                         "paper": bb[name], "ours": "yes" if lo <= bb[name] <= hi else "no", "unit": "",
                         "difference": None, "difference_kind": "absolute"})
    row("share of the ascent box not ruled out by the angle", None, bean["set"]["fraction"], rel=False)
    v = bean["verification"]
    row(f"verification angle (n {v['n']}, 95 % CI {v['ci95'][0]:.2f}-{v['ci95'][1]:.2f})", bb["simulated_repose_deg"],
        v["mean"], "deg", rel=False)
    row("verification error", 100 * bb["relative_error"], 100 * v["relative_error"], "%", rel=False)
    row("heaps run (paper: 7 ascent + 23 CCD + 10 verification)", 40, bean["runs"], rel=False)


def reproduce(experiment: Experiment, runner: Runner, *, out: Path, method: str = "check", preset: str = "paper",
              bean_bean_check: int | None = None, bean_overrides=None, steel_overrides=None, rig_overrides=None,
              check_repose: dict | None = None, seed_stream: int = 0) -> Reproduction:
    """The bean-steel calibration on ``experiment``, the paper check, and the bean-bean half (``method``: METHODS),
    then reproduce.json and report.md in ``out`` (finished runs are cached wherever ``runner`` keeps them; the CLI
    keeps them in OUT/cache).

    bean_bean_check : heaps of the bench's size at the paper's bean-bean values (``check_bean_bean``); default
        DEFAULT_CHECK_HEAPS for ``method="check"``, 0 (none) for the calibrations.
    preset : the bean-bean calibration's scale (PRESETS); the check always runs the bench's heaps.
    check_repose : setup keys over the bench's for the check's heaps (tests use tiny heaps).
    seed_stream : the bean-steel calibration's disjoint block of seeds (``steel.steel_seed``).
    """
    from calibration.paper.figures import bean_bean_check_figure, bean_figures, steel_figures, table4_figures
    from calibration.reproduce.render import markdown_report
    if method not in METHODS:
        raise InputError(f"method = {method!r}: must be one of {', '.join(METHODS)}")
    if preset not in PRESETS:
        raise InputError(f"preset = {preset!r}: must be one of {', '.join(PRESETS)}")
    if bean_bean_check is None:
        bean_bean_check = DEFAULT_CHECK_HEAPS if method == "check" else 0
    if (not isinstance(bean_bean_check, int) or isinstance(bean_bean_check, bool)
            or not (1 if method == "check" else 0) <= bean_bean_check <= MAX_CHECK_HEAPS):
        allowed = f"{1 if method == 'check' else 0}-{MAX_CHECK_HEAPS}"
        raise InputError(f"bean_bean_check = {bean_bean_check!r}: must be a number of heaps in {allowed}"
                         + (" (the check is the bean-bean half of method 'check')" if method == "check" else ""))
    start = time.perf_counter()
    out = Path(out)
    steel = calibrate_steel(experiment, runner, out_dir=out, steps_override=steel_overrides,
                            rig_overrides=rig_overrides, seed_stream=seed_stream)
    figures = steel_figures(steel, out)
    bean = None
    if method == "waves":
        from calibration.waves.figures import waves_pairs_figure
        bean = calibrate_bean_waves(experiment, steel.params, runner, preset=preset, out_dir=out,
                                    overrides=bean_overrides)
        figures.append(str(waves_pairs_figure(bean, out / "waves-pairs.png")))
    elif method == "paper":
        bean = calibrate_bean(experiment, steel.params, runner, preset=preset, out_dir=out, overrides=bean_overrides)
        figures += bean_figures(bean, out)
    check = (check_bean_bean(experiment, steel.params, runner, heaps=bean_bean_check, repose=check_repose, out_dir=out)
             if bean_bean_check else None)
    if check is not None:
        figures.append(str(bean_bean_check_figure(check.to_dict(), out / "bean-bean-check.png")))
    figures += table4_figures(out / "table4")
    result = Reproduction(method=method, preset=preset, experiment=experiment.source, out=str(out), jobs=runner.jobs,
                          steel=steel, bean=bean, figures=figures,
                          side_by_side=side_by_side(steel.to_dict(), None if bean is None else bean.to_dict(),
                                                    None if check is None else check.to_dict()),
                          paper_check=paper_checks(), wall_s=time.perf_counter() - start, bean_bean_check=check)
    write_atomically(out / "reproduce.json", dumps(result.to_dict()))
    write_atomically(out / "report.md", markdown_report(result.to_dict()))
    return result
