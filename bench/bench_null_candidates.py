"""Benchmark (issue 49): how often a candidate at its null strength was ranked as an explanation, before and after
its likelihood ratio was taken against its own nested null.

Virtual labs of the default 12-sphere bean (the cases of bench/bench_diagnose_bean.py: nothing hidden or a hidden
effect), diagnosed with every candidate named. For each candidate of each lab, from the same emulators and fits:

- ``before``: the rule until issue 49: LR = the base model's chi-square (on the base model's emulators) less the
  candidate's free fit's (on its own), p = 1/2 P(chi2_1 > LR), ranked as explaining when p < 0.01 / m, its own fit
  p > 0.01 and its held-out misfit no larger than the base's (as reported then);
- ``after``: the report's own ranking (the LR against the candidate's fit at strength 0 on its own emulators, 0 at
  the null, the held-out misfit never below the base's where the held-out error rose).

A candidate is *at its null* when its free fit's strength is 0 (to 1e-6 of its range). Appends one JSON line to
bench/results/null_candidates.jsonl. Usage:
python -m bench.bench_null_candidates TRIALS CASE [CASE ...] [--candidates A,B] [--first N] [--cache DIR]
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time

import numpy as np
from scipy import stats

from bench.bench_diagnose_bean import BASE, CASE_BASE, CASES, lab_groups
from bench.results_log import append_result
from calibration import MeasurementSet, Runner, diagnose
from calibration.diagnosis.diagnose import rank_on
from calibration.diagnosis.fit import at_null, fit
from calibration.diagnosis.plan import ModelSpec, make_plan
from calibration.diagnosis.ranking import p_threshold
from calibration.stats.rules import FIT_P_MIN

DEFAULT_CANDIDATES = "viscous_rolling_resistance,load_dependent_friction,cohesion"


def _before(plan, built: dict, report, candidates: list[str]) -> list[dict]:
    """Each candidate under the rule before issue 49, from the diagnosis's own emulators."""
    keys = {k for k, _ in plan.groups}
    _, base_chi2 = fit(plan, ModelSpec(None, {}), built[None].emulators, keys)
    rows = []
    tested = sum(1 for r in report.ranking if r.acts)
    by = {r.effect: r for r in report.ranking}
    for name in candidates:
        spec = ModelSpec.candidate(name)
        if not by[name].acts:
            continue
        theta, chi2 = fit(plan, spec, built[name].emulators, keys)
        null = at_null(theta[spec.strength_key], plan.names_bounds(spec)[1][-1])
        lr = max(base_chi2 - chi2, 0.0)
        p = 0.5 * float(stats.chi2.sf(lr, 1)) if lr > 0 else 1.0
        n, k = len(keys), len(theta)
        fit_p = float(stats.chi2.sf(chi2, max(n - k, 1)))
        after = by[name]
        # Held-out misfit as reported before (the free fit's own; the report's now never undercuts the base's where
        # the held-out error rose): recovered from the report's held-out errors.
        misfit_before = after.heldout_misfit if after.heldout_error <= after.heldout_error_base else None
        explains_before = (p < p_threshold(tested) and fit_p > FIT_P_MIN
                           and (misfit_before is None or misfit_before <= after.heldout_misfit_base))
        rows.append({"effect": name, "at_null": null, "strength": theta[spec.strength_key], "lr_before": lr,
                     "p_before": p, "explains_before": bool(explains_before), "lr_after": after.lr,
                     "p_after": after.p_value, "explains_after": after.effect == report.best or (
                         report.verdict == "ambiguous" and after.effect in report.ambiguous_between),
                     "at_null_after": after.at_null, "heldout_error": after.heldout_error,
                     "heldout_error_base": after.heldout_error_base, "reduction_after": after.reduction})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("trials", type=int)
    ap.add_argument("cases", nargs="+", choices=sorted(CASES))
    ap.add_argument("--candidates", default=DEFAULT_CANDIDATES)
    ap.add_argument("--first", type=int, default=1, help="the first lab seed")
    ap.add_argument("--replicates", type=int, default=10)
    ap.add_argument("--cache", default=None)
    args = ap.parse_args()
    candidates = args.candidates.split(",")
    runner = Runner(args.cache or tempfile.mkdtemp(prefix="bench-null-"), jobs=2, progress=False)
    summary = {}
    for case in args.cases:
        _, conditions, _, expected = CASES[case]
        trials = []
        for seed in range(args.first, args.first + args.trials):
            start = time.perf_counter()
            base = CASE_BASE.get(case, BASE)
            groups, _ = lab_groups(case, conditions, seed, runner, args.replicates, base)
            meas = MeasurementSet({k: np.array(v) for k, v in groups.items()}, f"virtual lab {case} {seed}")
            report = diagnose(meas, base, runner, candidates=candidates, repeats=2, per_axis=4)
            # The same plan and cache: its emulators are the report's, rebuilt from cached runs.
            plan = make_plan(meas, base, repeats=2, per_axis=4)
            _, built = rank_on(plan, runner, candidates)
            rows = _before(plan, built, report, candidates)
            trials.append({"seed": seed, "verdict": report.verdict, "best": report.best, "candidates": rows,
                           "wall_s": time.perf_counter() - start})
            print(json.dumps(trials[-1]), flush=True)
        null_rows = [r for t in trials for r in t["candidates"] if r["at_null"]]
        summary[case] = {
            "trials": len(trials), "expected": expected,
            "verdicts": {v: sum(t["verdict"] == v for t in trials) for v in ("effect", "none", "ambiguous", "unexplained")},
            "named_right": sum(t["best"] == expected for t in trials) if expected else None,
            "candidates_at_null": len(null_rows),
            "null_explaining_before": sum(r["explains_before"] for r in null_rows),
            "null_explaining_after": sum(r["explains_after"] for r in null_rows),
            "null_significant_before": sum(r["p_before"] < 0.01 for r in null_rows),
            "null_lr_after_max": max((r["lr_after"] for r in null_rows), default=None),
            # Look-alikes: every candidate but the hidden one, at its null or not (the bug inflated near-null fits).
            "rivals": sum(r["effect"] != expected for t in trials for r in t["candidates"]),
            "rivals_significant_before": sum(r["effect"] != expected and r["p_before"] < p_threshold(len(t["candidates"]))
                                             for t in trials for r in t["candidates"]),
            "rivals_significant_after": sum(r["effect"] != expected and r["p_after"] < p_threshold(len(t["candidates"]))
                                            for t in trials for r in t["candidates"]),
            "trials_rows": trials,
        }
        print(json.dumps({case: {k: v for k, v in summary[case].items() if k != "trials_rows"}}), flush=True)
    append_result("null_candidates", ",".join(args.cases), vars(args), {"summary": summary})


if __name__ == "__main__":
    main()
