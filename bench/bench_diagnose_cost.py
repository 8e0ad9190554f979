"""What a diagnosis costs from an empty cache, candidate by candidate (issue 29, item 1: the screen).

Each case: a virtual lab (the default 12-sphere bean, lab seed --lab-seed, its default noise) makes a bench's
7-condition set of one rig with a hidden effect; ``diagnose`` runs on it with every default candidate, from an
empty cache of its own, on --jobs workers. Recorded: the wall time (lab runs excluded: they are the bench's, not
the diagnosis's), the runs simulated, the verdict, and per candidate and rig the screen's shift (in measured se)
and the emulator runs it was given (0 when screened out; the report's own count, seeds condition by condition).

Cases: drops (7 heights 120-1000 mm x 15, velocity-dependent restitution k 0.25), slides (7 loads 0-300 g x 10,
load-dependent friction n 0.05), rolls (7 releases/inclines x 10, viscous rolling resistance 1 /s).

Usage: python -m bench.bench_diagnose_cost [CASE ...] [--jobs 2] [--lab-seed 1] [--out FILE.json] [--keep-cache DIR]
"""
import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

from beans.atomic import write_atomically
from calibration import Condition, Runner, diagnose, fake_lab
from tests.helpers import TWELVE_BASE as BASE

DROPS = [Condition("drop", (("drop_height_mm", float(h)),)) for h in (120, 250, 400, 550, 700, 850, 1000)]
SLIDES = [Condition("slide", (("added_load_g", float(g)), ("start_angle_deg", 5.0), ("tilt_rate_deg_s", 2.0)))
          for g in (0, 10, 30, 60, 100, 200, 300)]
ROLLS = [Condition("roll", (("incline_deg", float(b)), ("release_mm", float(s))))
         for s, b in ((25, 30), (50, 30), (75, 30), (100, 30), (50, 15), (50, 45), (50, 22.5))]
CASES = {
    "drops": (BASE.with_values({"effects.velocity_dependent_restitution.k": 0.25}), DROPS, 15, "velocity_dependent_restitution"),
    "slides": (BASE.with_values({"effects.load_dependent_friction.n": 0.05}), SLIDES, 10, "load_dependent_friction"),
    "rolls": (BASE.with_values({"effects.viscous_rolling_resistance.beta_1_s": 1.0}), ROLLS, 10, "viscous_rolling_resistance"),
}

parser = argparse.ArgumentParser()
parser.add_argument("cases", nargs="*", default=list(CASES), choices=list(CASES))
parser.add_argument("--jobs", type=int, default=2)
parser.add_argument("--lab-seed", type=int, default=1)
parser.add_argument("--out", default=None)
parser.add_argument("--keep-cache", default=None, metavar="DIR",
                    help="keep each case's (empty at the start) cache as DIR/CASE instead of deleting it")
args = parser.parse_args()


def emulator_runs(settings: dict, effect: str, rig: str, conditions: int) -> int:
    """Runs of one model's emulators on one rig, from the report's settings (their own count since seeds go
    condition by condition, 2026-12-22; before, from the grid's points and seeds)."""
    key = f"{effect} / {rig}"
    if "emulator_runs" in settings:
        return settings["emulator_runs"].get(key, 0)
    points, seeds = settings["design_points"].get(key, 0), settings["repeats_used"].get(key, 0)
    if not points:
        return 0
    coarse = (2 * settings["per_axis"] - 1) if effect == "base" else settings["per_axis"] ** 2
    return conditions * (min(points, coarse) * seeds + max(points - coarse, 0))


results = {}
for case in args.cases:
    truth, conditions, replicates, hidden = CASES[case]
    lab_cache = Path(tempfile.mkdtemp(prefix=f"cost-lab-{case}-"))
    meas = fake_lab(truth, conditions, Runner(lab_cache, jobs=args.jobs, progress=False), repeats=replicates,
                    seed=args.lab_seed)
    cache = Path(args.keep_cache) / case if args.keep_cache else Path(tempfile.mkdtemp(prefix=f"cost-{case}-"))
    if args.keep_cache and cache.exists():
        raise SystemExit(f"--keep-cache: {cache} exists; the wall is measured from an empty cache")
    t = time.perf_counter()
    report = diagnose(meas, BASE, Runner(cache, jobs=args.jobs, progress=False))
    wall = time.perf_counter() - t
    simulated = sum(1 for _ in cache.rglob("*.json"))
    rig = conditions[0].rig
    s = report.settings
    per_candidate = {name: {"acts": r[rig]["acts"], "shift_in_measured_se": r[rig]["shift_in_measured_se"],
                            "screen_runs": r[rig]["runs"],
                            "emulator_runs": emulator_runs(s, name, rig, len(conditions))}
                     for name, r in s["screen"].items()}
    # What a screened-out candidate would have cost without the screen: what the acting ones got on this rig
    # (every candidate gets the same grid and seeds there, refined alike for deterministic runs) -- an estimate.
    acting = sorted(c["emulator_runs"] for c in per_candidate.values() if c["acts"])
    for c in per_candidate.values():
        c["emulator_runs_without_screen"] = c["emulator_runs"] if c["acts"] else (acting[len(acting) // 2] if acting else None)
    results[case] = {"hidden": hidden, "verdict": report.verdict, "best": report.best, "wall_s": wall,
                     "runs_simulated": simulated, "base_emulator_runs": emulator_runs(s, "base", rig, len(conditions)),
                     "candidates": per_candidate, "conditions": len(conditions), "replicates": replicates,
                     "jobs": args.jobs, "lab_seed": args.lab_seed}
    print(json.dumps({case: results[case]}), flush=True)
    if not args.keep_cache:
        shutil.rmtree(cache, ignore_errors=True)
    shutil.rmtree(lab_cache, ignore_errors=True)
    if args.out:
        write_atomically(args.out, json.dumps(results, indent=1))

print("| case | verdict | wall | runs simulated | per candidate: screen shift (se) -> emulator runs |")
for case, r in results.items():
    cells = ", ".join(f"{n} {c['shift_in_measured_se']:.2g} -> {c['emulator_runs']} (without the screen "
                      f"~{c['emulator_runs_without_screen']})" for n, c in r["candidates"].items())
    print(f"| {case} | {r['verdict']} {r['best'] or ''} | {r['wall_s'] / 60:.1f} min | {r['runs_simulated']} | {cells} |")
