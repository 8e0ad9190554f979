"""Rates of `diagnose` with the default 12-sphere bean over seeded virtual-lab trials (issue 13).

Each trial: the virtual lab (seed = trial) simulates bench data with a hidden effect (or none, or one outside the
catalogue) and its default noise, 10 replicates a condition; diagnose starts from the base parameters with every
catalogue effect as a candidate. The emulator runs are the same in every trial of a case (same base parameters,
design and seeds), so after the first trial a trial costs its lab runs and the fits.

Cases: vdr (velocity-dependent restitution k 0.25, drops 120-700 mm), none (drops), air_drag (cd 0.47, its
physical size, drops), offset (every measured rebound +8 mm, a reading offset: outside the catalogue until
2026-12-21, now its rebound_reading_offset candidate), vrr (viscous rolling resistance beta 1 /s, rolls at
releases 25-100 mm and inclines 15-45 deg), roll_none (those rolls, nothing hidden), ldf (load-dependent friction n 0.1, slides with 0-300 g laid on the
carrier), cohesion (strength 0.5 bean weights, those slides and drops at 50, 120, 360 mm), bench_vrr and
bench_none (a whole bench in one set: drops at 120-700 mm, the slides with loads and the rolls; viscous rolling
resistance hidden, acting on the rolls only, or nothing hidden), silo_cohesion and silo_none (small silo
discharges, SILOS: cohesion to steel at 2 bean weights hidden, or nothing; from SILO_BASE, the paper's bean-bean
values, since the silo's base parameter is bean-bean rolling friction), bed_vdr and bed_none (aimed drops onto a
bed of glued beans, BED_DROPS: velocity-dependent restitution k 0.25 hidden, or nothing, or bed_offset: every
rebound read 8 mm high; from SILO_BASE), bed_set_* (the 7-condition bed set, docs/bed-set.csv: nothing, cohesion
between beans at 1.5 or 2.0 bean weights, viscous rolling between beans, or cohesion between beans hidden and not a
candidate) and mixed_* (the bed set and the silos).

Usage: python -m bench.bench_diagnose_bean TRIALS CASE [CASE ...] [--cache DIR] [--candidates A,B] [--first N]
[--follow-up N] [--grid N];
one JSON line a trial on stdout,
then a summary line per case.
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

from beans.effects import REGISTRY
from calibration import Condition, MeasurementSet, Runner, diagnose, fake_lab
from calibration.data.measurements import load_conditions
from bench.results_log import append_result
from calibration.stats.rules import CONFIRMED_MISFIT_SHARE

from tests.helpers import SILO_PARAMS as SILO_BASE, TWELVE_BASE as BASE, TWELVE_DROPS as DROPS, TWELVE_ROLLS as ROLLS
from tests.helpers import TWELVE_SLIDES as SLIDES
LOW_DROPS = [Condition("drop", (("drop_height_mm", float(h)),)) for h in (50, 120, 360)]
# A whole bench in one set (issue 29 item 4): four drop heights of the 7-height design (their runs shared with the
# drop cases), the slides with loads and the rolls.
BENCH = [Condition("drop", (("drop_height_mm", float(h)),)) for h in (120, 300, 500, 700)] + SLIDES + ROLLS
# Small silo discharges of the 12-sphere bean (100 beans, a 50 mm silo; a discharge ~6 s of a core, ~20 s with
# cohesion's per-step queries), orifices 4.7-5.6 bean diameters; from tests.helpers.SILO_PARAMS.
SILOS = [Condition("hopper", (("n_seeds", 100), ("orifice_diameter_mm", d), ("silo_diameter_mm", 50.0)))
         for d in (32.0, 35.0, 38.0)]
# Aimed drops onto a bed of glued beans (issue 45 item 1: they recalibrate bean-bean restitution), four heights on a
# 30 mm bed (~1 s a run), from SILO_BASE as the silo's.
DOCS = Path(__file__).resolve().parents[1] / "docs"
BED_DROPS = load_conditions(DOCS / "bed-drops.csv")  # the README's worked example
# A bed set (issue 45 item 4): three aimed bed drops, the default sled and bed rolls at three inclines: seven
# conditions, each bean-bean parameter informed by its own rig, and two rigs (drops, rolls) with a condition to hold
# out. Its one home is docs/bed-set.csv: `beancal fake-lab --conditions docs/bed-set.csv --seed N` is this bench's
# lab N.
BED_SET = load_conditions(DOCS / "bed-set.csv")
BEAN_BEAN_CANDIDATES = ["cohesion_between_beans", "viscous_rolling_between_beans"]
CASE_BASE = {"silo_cohesion": SILO_BASE, "silo_none": SILO_BASE,  # cases whose base is not --params / BASE
             "bed_vdr": SILO_BASE, "bed_none": SILO_BASE, "bed_offset": SILO_BASE}
CASE_BASE.update({c: SILO_BASE for c in ("bed_set_none", "bed_set_cohesion", "bed_set_cohesion_top", "bed_set_vrb",
                                         "bed_set_outside", "mixed_none", "mixed_cohesion", "mixed_cohesion_top")})
CASES = {  # the hidden effect (added to the base), conditions, offset added to measured rebounds (mm), the
    # effect that should be named
    "vdr": ({"effects.velocity_dependent_restitution.k": 0.25}, DROPS, 0.0, "velocity_dependent_restitution"),
    "none": ({}, DROPS, 0.0, None),
    "air_drag": ({"effects.air_drag.cd": 0.47}, DROPS, 0.0, None),
    "offset": ({}, DROPS, 8.0, None),
    "vrr": ({"effects.viscous_rolling_resistance.beta_1_s": 1.0}, ROLLS, 0.0, "viscous_rolling_resistance"),
    "roll_none": ({}, ROLLS, 0.0, None),   # issue 49: rolls with nothing hidden, where a null candidate "explained"
    "ldf": ({"effects.load_dependent_friction.n": 0.1}, SLIDES, 0.0, "load_dependent_friction"),
    "cohesion": ({"effects.cohesion.strength": 0.5}, SLIDES + LOW_DROPS, 0.0, "cohesion"),
    "bench_vrr": ({"effects.viscous_rolling_resistance.beta_1_s": 1.0}, BENCH, 0.0, "viscous_rolling_resistance"),
    "bench_none": ({}, BENCH, 0.0, None),
    "silo_cohesion": ({"effects.cohesion.strength": 2.0}, SILOS, 0.0, "cohesion"),
    "silo_none": ({}, SILOS, 0.0, None),
    "bed_vdr": ({"effects.velocity_dependent_restitution.k": 0.25}, BED_DROPS, 0.0, "velocity_dependent_restitution"),
    "bed_none": ({}, BED_DROPS, 0.0, None),
    # The look-alike of bed_vdr (issue 45 item 5): every measured bed-drop rebound +8 mm, a reading offset.
    "bed_offset": ({}, BED_DROPS, 8.0, "rebound_reading_offset"),
    # Effects between beans on the bed set and on bed + silo sets (issue 45 item 4). Cohesion between beans at its
    # detection limit on the bed set (1.47-1.50 bean weights in the ten `none` labs' reports; emulator-limited:
    # 1.46 with 4x the replicates) and at the top of its range (2.0; twice the limit lies outside it,
    # docs/diagnosis-rates.md).
    "bed_set_none": ({}, BED_SET, 0.0, None),
    "bed_set_cohesion": ({"effects.cohesion_between_beans.strength": 1.5}, BED_SET, 0.0, "cohesion_between_beans"),
    "bed_set_cohesion_top": ({"effects.cohesion_between_beans.strength": 2.0}, BED_SET, 0.0, "cohesion_between_beans"),
    "bed_set_vrb": ({"effects.viscous_rolling_between_beans.beta_1_s": 1.0}, BED_SET, 0.0,
                    "viscous_rolling_between_beans"),
    # Outside the catalogue: cohesion between beans hidden and left out of the candidates (CASE_CANDIDATES).
    "bed_set_outside": ({"effects.cohesion_between_beans.strength": 2.0}, BED_SET, 0.0, None),
    "mixed_none": ({}, BED_SET + SILOS, 0.0, None),
    "mixed_cohesion": ({"effects.cohesion_between_beans.strength": 1.5}, BED_SET + SILOS, 0.0,
                       "cohesion_between_beans"),
    "mixed_cohesion_top": ({"effects.cohesion_between_beans.strength": 2.0}, BED_SET + SILOS, 0.0,
                          "cohesion_between_beans"),
}
# Cases diagnosed with other candidates than --candidates: the bean-bean cases test the effects between beans
# beside the default catalogue; the outside case leaves the hidden one out.
_BEAN_BEAN_CASES = ("bed_set_none", "bed_set_cohesion", "bed_set_cohesion_top", "bed_set_vrb", "mixed_none",
                    "mixed_cohesion", "mixed_cohesion_top")
CASE_CANDIDATES = {c: REGISTRY.default_candidates() + BEAN_BEAN_CANDIDATES for c in _BEAN_BEAN_CASES}
CASE_CANDIDATES["bed_set_outside"] = REGISTRY.default_candidates() + ["viscous_rolling_between_beans"]


FOLLOW_UP_SEED = 500   # a follow-up's lab seed is the trial's + this (disjoint from labs 1-499)


def lab_groups(case: str, conditions: list, seed: int, runner: Runner, replicates: int,
               base=BASE) -> tuple[dict, int]:
    """The virtual lab's measured values of ``case`` at ``conditions``: {(condition, observable): [values]}."""
    hidden, _, offset, _ = CASES[case]
    measured = fake_lab(base.with_values(hidden), conditions, runner, repeats=replicates, seed=seed)
    groups = {(cond, obs): list(values + (offset if obs == "rebound_mm" else 0.0))
              for (cond, obs), values in measured.groups.items()}
    return groups, measured.failed_runs


def outcome(report) -> dict:
    """What a trial records of one diagnosis."""
    # The named effect's row (it may rank below a candidate that failed the held-out guard), else the top row.
    top = next((r for r in report.ranking if r.effect == report.best), report.ranking[0])
    return {"verdict": report.verdict, "best": report.best, "top": top.effect,
            "reduction": top.reduction, "p_value": top.p_value, "base_p": report.base.p_value,
            "base_heldout": report.base.heldout_error, "base_misfit": report.base.heldout_misfit,
            "heldout_error_drop": 1 - top.heldout_error / report.base.heldout_error,
            "heldout_error_drop_by_rig": {rig: 1 - top.heldout_error_by_rig[rig] / e
                                          for rig, e in report.base.heldout_error_by_rig.items()},
            "ranking": [{**{k: getattr(r, k) for k in ("effect", "chi2", "chi2_nested", "p_value", "fit_p_value",
                                                      "heldout_misfit", "reduction", "heldout_error")},
                         # each condition left out: its prediction's relative error and that error's noise sd (the
                         # held-out rules of bench/bench_verdict_heldout.py are judged on these)
                         "heldout": [[h.condition, h.relative_error, h.noise_relative_sd] for h in r.heldout]}
                        for r in report.ranking],
            "ambiguous_between": list(report.ambiguous_between),
            "recommended_between": None if report.recommended_between is None else list(report.recommended_between),
            "recommendation": [{k: r.get(k) for k in ("condition", "relative_difference", "separation_se",
                                                      "separation_after_refit_se", "separation_after_refit_by_model")}
                               for r in report.recommendation or []],
            "repeats_used": report.settings["repeats_used"],
            # Under `none`: each candidate's smallest strength these conditions would detect (80 % of the time).
            "detectable": {d["effect"]: d.get("detectable") for d in report.power or []}}


def trial(case: str, seed: int, runner: Runner, candidates=None, heights=None, replicates=10,
          follow_up: int = 0, base=BASE, grid: int = 4) -> dict:
    """One virtual lab diagnosed; with ``follow_up`` > 0 and a recommendation (an ambiguous verdict, a named
    effect not yet confirmed, or `none` with a candidate that acts: recommend.models_to_tell_apart), the lab then
    measures the first ``follow_up``
    recommended conditions (the same replicates, its own seeds) and the whole set is diagnosed again, as a user
    would after reading the recommendation."""
    _, conditions, _, _ = CASES[case]
    base = CASE_BASE.get(case, base)
    candidates = CASE_CANDIDATES.get(case, candidates)
    if heights and conditions is DROPS:
        conditions = [Condition("drop", (("drop_height_mm", float(h)),)) for h in heights]
    start = time.perf_counter()
    groups, failed = lab_groups(case, conditions, seed, runner, replicates, base)
    meas = MeasurementSet({k: np.array(v) for k, v in groups.items()}, f"virtual lab {case} {seed}")
    report = diagnose(meas, base, runner, repeats=2, per_axis=grid, candidates=candidates)
    out = {"case": case, "seed": seed, **outcome(report), "earlier_rule": earlier_rule(report), "lab_failed": failed}
    if follow_up and report.recommendation:
        extra = [Condition(r["rig"], tuple(sorted(r["setup"].items()))) for r in report.recommendation[:follow_up]]
        more, more_failed = lab_groups(case, extra, seed + FOLLOW_UP_SEED, runner, replicates, base)
        merged = MeasurementSet({k: np.array(v) for k, v in {**groups, **more}.items()},
                                f"virtual lab {case} {seed} and its follow-up")
        out["follow_up"] = {"conditions": [c.label() for c in extra], "lab_failed": more_failed,
                            **outcome(diagnose(merged, base, runner, repeats=2, per_axis=grid, candidates=candidates))}
    out["wall_s"] = round(time.perf_counter() - start, 1)
    return out


def earlier_rule(report) -> str | None:
    """The verdict's effect under the rule before 2026-12-16 (held-out misfit cut >= 30 % and LR p < 0.01,
    best held-out first), for comparison on the same trials; None when no candidate passed it."""
    passing = sorted((r for r in report.ranking if r.reduction >= 0.3 and r.p_value < 0.01),
                     key=lambda r: r.heldout_misfit)
    return passing[0].effect if passing else None


def summary(case: str, rows: list[dict]) -> dict:
    """Verdict shares over a case's trials. Naming the measurement-model candidate on the offset case is right (it
    is what was hidden), so a confident wrong effect is verdict `effect` with any other name."""
    expected = CASES[case][3] or ("rebound_reading_offset" if case == "offset" else None)
    n = len(rows)
    right = [r for r in rows if r["verdict"] == "effect" and r["best"] == expected]
    after = [r.get("follow_up", r) for r in rows]   # the verdicts once an ambiguous lab has followed its advice
    out = {"case": case, "trials": n,
           **{v: sum(r["verdict"] == v for r in rows) / n for v in ("none", "ambiguous", "unexplained")},
           "confident_wrong_effect": sum(r["verdict"] == "effect" and r["best"] != expected for r in rows) / n,
           "median_wall_s": float(np.median([r["wall_s"] for r in rows])), "first_trial_wall_s": rows[0]["wall_s"]}
    limits = [r["detectable"] for r in rows if r.get("detectable")]
    if limits:   # each candidate's detection limit these labs' reports gave (1x replicates), median and range
        found = {e: [d[e]["1x replicates"] for d in limits if d.get(e) and d[e].get("1x replicates") is not None]
                 for e in limits[0]}
        out["detectable_1x"] = {e: [float(np.median(v)), min(v), max(v)] if v else None for e, v in found.items()}
    if expected:
        out.update({"named_with_verdict_effect": len(right) / n,
                    "named_by_earlier_rule": sum(r["earlier_rule"] == expected for r in rows) / n,
                    "median_reduction_when_named": float(np.median([r["reduction"] for r in right])) if right else None,
                    "median_heldout_error_drop_when_named": (float(np.median([r["heldout_error_drop"] for r in right]))
                                                             if right else None)})
        if any("follow_up" in r for r in rows):
            out["followed_up"] = sum("follow_up" in r for r in rows)
            out["named_after_follow_up"] = sum(r["verdict"] == "effect" and r["best"] == expected for r in after) / n
            out["confident_wrong_after_follow_up"] = sum(r["verdict"] == "effect" and r["best"] != expected
                                                         for r in after) / n
            # A named effect to confirm (issue 29 item 5): how often the recommended condition, measured, leaves it
            # named with its held-out misfit beyond noise at most CONFIRMED_MISFIT_SHARE of the base model's, and
            # how often its held-out error itself then falls by half.
            confirming = [r for r in rows if "follow_up" in r and r["verdict"] == "effect"]
            if confirming:
                still = [r["follow_up"] for r in confirming
                         if r["follow_up"]["verdict"] == "effect" and r["follow_up"]["best"] == expected]
                out["confirming_follow_ups"] = len(confirming)
                out["confirmed_after_follow_up"] = sum(f["reduction"] >= 1 - CONFIRMED_MISFIT_SHARE for f in still)
                out["heldout_error_halved_after_follow_up"] = sum(f["heldout_error_drop"] >= 0.5 for f in still)
        by_rig = [r["heldout_error_drop_by_rig"] for r in right if "heldout_error_drop_by_rig" in r]
        if by_rig:
            out["median_heldout_error_drop_by_rig_when_named"] = {
                rig: float(np.median([d[rig] for d in by_rig])) for rig in by_rig[0]}
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("trials", type=int)
    parser.add_argument("cases", nargs="+", choices=sorted(CASES))
    parser.add_argument("--cache", default="/tmp/bench-diagnose-bean-cache")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--first", type=int, default=1, help="the first virtual-lab seed")
    parser.add_argument("--heights", help="drop heights for the drop cases, mm, comma-separated "
                                          "(default 120,250,400,550,700)")
    parser.add_argument("--replicates", type=int, default=10, help="replicates a condition in the virtual lab")
    parser.add_argument("--candidates", help="comma-separated effects (default: the whole catalogue)")
    parser.add_argument("--follow-up", type=int, default=0, metavar="N",
                        help="after a recommendation (an ambiguous verdict, a named effect not yet confirmed, or "
                             "none with a candidate that acts), "
                             "measure the first N recommended conditions and diagnose again")
    parser.add_argument("--grid", type=int, default=4, help="emulator design points per parameter axis (default 4)")
    parser.add_argument("--params", metavar="PARAMS.json",
                        help="base parameters, as beancal reads them (default: bean-steel 0.47, 0.45, 0.09; bean-bean "
                             "0.5, 0, 0, which no drop, slide or roll of one bean or a glued slider touches). With the "
                             "params.json of a beancal diagnose, its --cache holds these trials' emulator runs too")
    parser.add_argument("--log", metavar="PART", help="append each case's summary to bench/results/diagnose_bean.jsonl "
                                                     "under this description")
    args = parser.parse_args()
    runner = Runner(args.cache, jobs=args.jobs, progress=False)
    if args.params:
        from calibration.data import load_params
        BASE = load_params(args.params).without_effects()
    for case in args.cases:
        rows = []
        for seed in range(args.first, args.first + args.trials):
            rows.append(trial(case, seed, runner, args.candidates.split(",") if args.candidates else None,
                              [float(h) for h in args.heights.split(",")] if args.heights else None, args.replicates,
                              args.follow_up, BASE, args.grid))
            print(json.dumps(rows[-1]), flush=True)
        print(json.dumps(summary(case, rows)), flush=True)
        if args.log:
            append_result("diagnose_bean", f"{args.log} ({case})", {**vars(args), "cases": [case]}, summary(case, rows))
