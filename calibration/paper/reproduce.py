"""`beancal reproduce`: the paper's whole method end to end on one experiment.

steel calibration (drop, slide, roll; single factor) -> bean-bean calibration (repose: steepest ascent, CCD,
quadratic surfaces, optimum, verification) -> a report folder: result JSON, CSV of every run, PNG figures and a
Markdown report (calibration.paper.render) with the side-by-side table (paper / ours / difference) and the paper check.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from beans.atomic import write_atomically
from calibration.data.experiment import Experiment
from calibration.data.jsonio import dumps
from calibration.data.paper import paper_data, paper_table2
from calibration.errors import InputError
from calibration.paper.bean import FACTORS, BeanCalibration, calibrate_bean
from calibration.paper.presets import STEEL_PRESETS
from calibration.paper.bean_check import BeanBeanCheck, check_bean_bean
from calibration.paper.checks import paper_checks
from calibration.paper.steel import SteelCalibration, calibrate_steel
from calibration.run.runner import Runner
from calibration.waves.calibrate import WavesCalibration, calibrate_bean_waves
from rigs.contract import package_version



@dataclass(frozen=True)
class Reproduction:
    """The paper's method end to end: both calibrations, the side-by-side table, the paper check, the figures."""

    preset: str
    experiment: str
    out: str
    jobs: int | None
    steel: SteelCalibration
    bean: BeanCalibration | WavesCalibration
    figures: list
    side_by_side: list
    paper_check: list
    wall_s: float
    version: str = field(default_factory=package_version)
    bean_bean_check: BeanBeanCheck | None = None   # full-scale heaps at the paper's values, when asked for

    @property
    def params(self) -> dict:
        return {**self.steel.params, **{k: self.bean.params[k] for k in FACTORS}}

    @property
    def method(self) -> str:
        return "waves" if isinstance(self.bean, WavesCalibration) else "paper"

    @property
    def verification(self) -> dict:
        """Per rig: the bench value, the calibrated model's verification mean and the relative error."""
        out = {}
        for rig, v in [*((s.rig, s.verification) for s in self.steel.steps), ("repose", self.bean.chosen)]:
            # One Verification type for every step and both bean-bean methods: the same keys everywhere.
            out[rig] = {"observable": v.observable, "measured": v.bench, "simulated": v.mean, "bench": v.bench,
                        "mean": v.mean, "sd": v.sd, "n": v.n, "ci95": None if v.ci95 is None else list(v.ci95),
                        "relative_error": v.relative_error}
        return out

    def to_dict(self) -> dict:
        return {"preset": self.preset, "method": self.method, "version": self.version, "experiment": self.experiment, "out": self.out,
                "jobs": self.jobs, "params": self.params, "verification": self.verification,
                "steel": {"params": dict(self.steel.params), "steps": [s.to_dict() for s in self.steel.steps]}, "bean": self.bean.to_dict(),
                "figures": self.figures, "side_by_side": self.side_by_side, "paper_check": self.paper_check,
                "wall_s": self.wall_s,
                **({} if self.bean_bean_check is None else {"bean_bean_check": self.bean_bean_check.to_dict()})}


def side_by_side(steel: dict, bean: dict) -> list[dict]:
    """Rows (quantity, paper, ours, difference) of every number the paper reports that we recompute."""
    ref = paper_data()["reference"]
    rows = []
    if bean.get("method") == "waves":
        return _side_by_side_waves(steel, bean, ref)

    row = _row_adder(rows)
    _steel_rows(row, steel, ref)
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
    return rows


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
        row(f"bean-steel {short.replace('_', ' ')}", p["value"], s["value"] if s["value"] is not None else s["value_used"])
        row(f"  response curve R² ({s['rig']} test)", p["r2"], s["r2"], rel=False)
        v = s.get("verification") or {}
        ci = v.get("ci95")
        spread = f" (n {v.get('n')}, 95 % CI {ci[0]:.4g}-{ci[1]:.4g})" if ci else ""
        row(f"  verification error vs {s['measured']:g}{spread}", 100 * p["relative_error"],
            100 * s["relative_error"], "%", rel=False)


def _side_by_side_waves(steel: dict, bean: dict, ref: dict) -> list[dict]:
    """The steel rows, then the waves' answer beside the paper's: the point, whether the paper's values lie in the
    set's ranges, the verification; the heaps each method ran."""
    rows = []
    row = _row_adder(rows)
    _steel_rows(row, steel, ref)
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
    return rows


def reproduce(experiment: Experiment, runner: Runner, *, out: Path, preset: str = "fast", bean_overrides=None,
              steel_overrides=None, rig_overrides=None, method: str = "paper", bean_bean_check: int = 0,
              check_repose: dict | None = None) -> Reproduction:
    """Both calibrations on ``experiment``, then reproduce.json and report.md in ``out`` (finished runs are cached
    wherever ``runner`` keeps them; the CLI keeps them in OUT/cache). ``bean_bean_check``: that many heaps of the
    bench's size at the paper's bean-bean values (``check_bean_bean``; ``check_repose``: setup keys over the bench's,
    for tests), 0 for none."""
    from calibration.paper.figures import bean_figures, steel_figures
    from calibration.paper.render import markdown_report
    if preset not in STEEL_PRESETS:
        raise InputError(f"preset = {preset!r}: must be one of {', '.join(STEEL_PRESETS)}")
    if method not in ("paper", "waves"):
        raise InputError(f"method = {method!r}: must be 'paper' or 'waves'")
    if not isinstance(bean_bean_check, int) or isinstance(bean_bean_check, bool) or not 0 <= bean_bean_check <= 50:
        raise InputError(f"bean_bean_check = {bean_bean_check!r}: must be a number of heaps in 0-50")
    start = time.perf_counter()
    out = Path(out)
    steel = calibrate_steel(experiment, runner, out_dir=out, steps_override=steel_overrides or STEEL_PRESETS[preset],
                            rig_overrides=rig_overrides)
    figures = steel_figures(steel, out)
    if method == "waves":
        from calibration.waves.figures import waves_pairs_figure
        bean = calibrate_bean_waves(experiment, steel.params, runner, preset=preset, out_dir=out,
                                    overrides=bean_overrides)
        figures.append(str(waves_pairs_figure(bean, out / "waves-pairs.png")))
    else:
        bean = calibrate_bean(experiment, steel.params, runner, preset=preset, out_dir=out, overrides=bean_overrides)
        figures += bean_figures(bean, out)
    check = (check_bean_bean(experiment, steel.params, runner, heaps=bean_bean_check, repose=check_repose, out_dir=out)
             if bean_bean_check else None)
    result = Reproduction(preset=preset, experiment=experiment.source, out=str(out), jobs=runner.jobs, steel=steel,
                          bean=bean, figures=figures, side_by_side=side_by_side(steel.to_dict(), bean.to_dict()),
                          paper_check=paper_checks(), wall_s=time.perf_counter() - start, bean_bean_check=check)
    write_atomically(out / "reproduce.json", dumps(result.to_dict()))
    write_atomically(out / "report.md", markdown_report(result.to_dict()))
    return result
