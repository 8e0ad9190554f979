"""Benchmark (issue 42): how far the bean-steel answer moves with the seeds, and whether its own CI says so.

Two parts, both on the default 12-sphere bean at the paper's bench values (assets/paper.toml):

``levels``  the restitution step's first sweep alone (the paper's 7 levels x 10 drops), repeated on K disjoint seed
            streams twice: with every level on the same ten seeds (the paper's practice and this project's before
            issue 42) and with every level on its own seeds. For each: the solutions' mean and sd across streams,
            and how often the bootstrap's 95 % CI from one stream holds the mean of all the others (its coverage).
``streams`` the whole calibration (``calibrate_steel``: the paper's pass, the set checked on every test, further
            passes) on S disjoint seed streams: the sequential and consistent values, each value's CI, each test's
            verification at the final set, how many are within the paper's error or hold the bench in their CI.

Appends one JSON line per part to bench/results/steel_streams.jsonl (commit, date, machine, argv, the figures).
Usage: python -m bench.bench_steel_streams [--part levels|streams|both] [--streams S] [--level-streams K] [--jobs N]
"""
from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time

import numpy as np

from beans import ContactPair, ContactParams
from calibration.data.experiment import Experiment
from calibration.data.setups import build_rig
from calibration.paper.steel import calibrate_steel
from calibration.paper.steel_plan import paper_steps
from calibration.paper.steel_step import UNUSED_BEAN_BEAN, steel_seed
from calibration.run.runner import Runner
from calibration.run.spec import RunSpec
from calibration.stats.curve_root import bootstrap_root, fit_quadratic, invert_quadratic
from calibration.stats.rules import summarize

from bench.results_log import append_result

def part_levels(k: int, runner: Runner) -> dict:
    """The restitution step's first sweep on k streams, shared seeds against disjoint seeds."""
    d = paper_steps(Experiment.load(None))[0]
    rig = build_rig(d.rig, d.setup)
    base = ContactParams(UNUSED_BEAN_BEAN, ContactPair(0.5, 0.0, 0.0))
    grid = np.linspace(d.low, d.high, d.levels)
    out = {}
    for layout in ("shared", "disjoint"):
        rows = []
        for stream in range(k):
            # Stream numbers 100+ keep these runs off every seed the calibration itself uses by default.
            def seed(i, j):
                return (steel_seed(100 + stream, 0, 0, 0, j) if layout == "shared"
                        else steel_seed(100 + stream, 0, 0, i, j))
            specs = [RunSpec.of(rig, base.with_values({d.param: float(x)}), seed(i, j), point=i)
                     for i, x in enumerate(grid) for j in range(d.repeats)]
            runs = runner.run(specs, label=f"{layout} seeds, stream {stream}")
            level_runs = [runs.values(i, d.observable) for i in range(len(grid))]
            coeffs, _ = fit_quadratic(grid, [np.mean(v) for v in level_runs], [len(v) for v in level_runs])
            value, status, _ = invert_quadratic(coeffs, d.measured, d.low, d.high)
            ci = None
            if value is not None:
                ci = bootstrap_root(grid, level_runs, d.measured, d.low, d.high, value, seed=stream).ci95
            rows.append({"stream": stream, "value": value, "status": status, "ci95": ci})
        values = [r["value"] for r in rows if r["value"] is not None]
        # Coverage: does one stream's CI hold the mean of the other streams' solutions (a leave-one-out truth)?
        held = []
        for i, r in enumerate(rows):
            others = [v["value"] for j, v in enumerate(rows) if j != i and v["value"] is not None]
            if r["ci95"] and None not in r["ci95"] and others:
                held.append(r["ci95"][0] <= statistics.mean(others) <= r["ci95"][1])
        half = [(r["ci95"][1] - r["ci95"][0]) / 2 for r in rows if r["ci95"] and None not in r["ci95"]]
        s = summarize(values)
        out[layout] = {"streams": k, "solved": len(values), "mean": s.mean, "sd": s.sd, "se_of_mean": s.se,
                       "median_ci_half_width": statistics.median(half) if half else None,
                       "coverage_of_others_mean": (sum(held) / len(held)) if held else None, "rows": rows}
        print(layout, {key: v for key, v in out[layout].items() if key != "rows"}, flush=True)
    return out


def part_streams(streams: list[int], runner: Runner) -> dict:
    """The whole bean-steel calibration on each stream."""
    experiment = Experiment.load(None)
    rows = []
    for stream in streams:
        start = time.perf_counter()
        result = calibrate_steel(experiment, runner, seed_stream=stream)
        wall = time.perf_counter() - start
        last = result.passes[-1]
        tests = {}
        for c in last.checks:
            v = c.verification
            tests[c.rig] = {"mean": v.mean, "ci95": v.ci95, "n": v.n, "relative_error": v.relative_error,
                            "allowed": c.allowed_error, "failed": c.failed,
                            "within_error": v.relative_error <= c.allowed_error,
                            "ci_holds_bench": v.ci95 is not None and v.ci95[0] <= v.bench <= v.ci95[1]}
        first = result.passes[0]
        rows.append({
            "stream": stream, "wall_s": wall, "passes": len(result.passes), "consistent": result.consistent,
            "sequential": result.sequential, "params": result.params,
            "ci95": {s.param: s.ci95 for s in result.steps},
            "sequential_ci95": {s.param: s.ci95 for s in first.steps},
            "runs": {s.param: sum(s.level_runs) for s in result.steps},
            "tests": tests,
            "assumptions": {c.rig: {"paired": c.paired, "holds": c.assumption_holds} for c in first.checks
                            if c.assumption},
            "step_verdicts": {s.param: s.verdict for s in result.steps},
            "warnings": result.warnings()})
        print(json.dumps({k: rows[-1][k] for k in ("stream", "wall_s", "passes", "consistent", "params")}), flush=True)
    summary = {}
    for key in ("bean_steel.restitution", "bean_steel.static_friction", "bean_steel.rolling_friction"):
        for which in ("sequential", "params"):
            s = summarize([r[which][key] for r in rows])
            summary[f"{which}:{key}"] = {"mean": s.mean, "sd": s.sd, "min": min(r[which][key] for r in rows),
                                         "max": max(r[which][key] for r in rows)}
    ok = {rig: sum(r["tests"][rig]["within_error"] or r["tests"][rig]["ci_holds_bench"] for r in rows)
          for rig in rows[0]["tests"]}
    return {"streams": streams, "summary": summary, "tests_within_error_or_ci_holds": ok,
            "consistent": sum(r["consistent"] for r in rows), "median_wall_s": statistics.median(r["wall_s"] for r in rows),
            "rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--part", choices=("levels", "streams", "both"), default="both")
    ap.add_argument("--streams", type=int, default=5, help="disjoint seed streams of the whole calibration (>= 5)")
    ap.add_argument("--first-stream", type=int, default=0, help="the first stream (default 0, the CLI's default)")
    ap.add_argument("--level-streams", type=int, default=20, help="streams of the levels part")
    ap.add_argument("--jobs", type=int, default=None)
    ap.add_argument("--cache", default=None, help="run cache (default a new temporary folder: every run made here)")
    args = ap.parse_args()
    runner = Runner(args.cache or tempfile.mkdtemp(prefix="bench-steel-streams-"), jobs=args.jobs, progress=False)
    argv = vars(args)
    if args.part in ("levels", "both"):
        start = time.perf_counter()
        figures = part_levels(args.level_streams, runner)
        figures["wall_s"] = time.perf_counter() - start
        append_result("steel_streams", "levels", argv, figures)
    if args.part in ("streams", "both"):
        figures = part_streams(list(range(args.first_stream, args.first_stream + args.streams)), runner)
        append_result("steel_streams", "streams", argv, figures)
        print(json.dumps({k: v for k, v in figures.items() if k != "rows"}, indent=1))


if __name__ == "__main__":
    main()
