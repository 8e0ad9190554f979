"""BENCHMARKS.md, generated: each benchmark's latest figures (one row a benchmark and part, from
bench/results/*.jsonl), its target, commit and date; the narrative lives per topic under docs/.

    python -m bench.benchmarks_table           # rewrite BENCHMARKS.md
    python -m bench.benchmarks_table --check   # exit 1 if BENCHMARKS.md is not what the rows give

tests/test_benchmarks_table.py runs the check, so the table never drifts from its data. A row is appended by
bench/results_log.append_result (the one home of a result row); rows transcribed from the old hand-written log say
so (``transcribed_from``)."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
OUT = ROOT / "BENCHMARKS.md"

# What each benchmark is held to (the brief's and the issues' targets), and where its narrative is.
TARGETS = {
    "reproduce": ("the main job within ~15 min on 2 cores; every verification within the paper's error",
                  "docs/bean-steel-uncertainty.md"),
    "suite": ("full suite < 12 min on a fresh clone, fast lane < 3 min (issue 43)", "docs/runs-and-speed.md"),
    "steel_streams": ("the bean-steel answer's CI covers other streams' answers ~95 %", "docs/bean-steel-uncertainty.md"),
    "null_candidates": ("no candidate at its null explains (0 before/after)", "docs/diagnosis-rates.md"),
    "diagnose_bean": ("hidden effect named >= 90 %, nothing hidden -> none >= 90 %, never confidently wrong",
                      "docs/diagnosis-rates.md"),
    "verdict_rules": ("a verdict rule changes only if it names more and is never confidently wrong on the look-alike's "
                      "labs (issue 45 item 5)", "docs/diagnosis-rates.md"),
    "waves_virtual_lab": ("each bean-bean parameter's set halved against the heap alone; the truth kept",
                          "docs/waves.md"),
    "photos": ("no unflagged answer more than 1 deg off", "docs/photos.md"),
    "bean_bean_tests": ("a rolling test that moves with rolling friction apart from static friction; a sled with onset "
                        "sd <= 1.8 deg and >= 10 deg across static friction's box (issue 44)",
                        "docs/bean-bean-information.md"),
    "waves_labs": ("each bean-bean parameter <= 50 % of its box on three full-scale labs, the truth kept (issue 44)",
                   "docs/waves.md"),
    "effect_cost": ("an effect's silo or heap run <= 1.5x a plain one's CPU, readings unchanged to the last bit "
                    "(issue 45 item 3)", "docs/diagnosis-rates.md"),
    "heldout_widening": ("the truth kept in >= 95 % of seeded lab-like trials, widened at least as often as not",
                         "docs/waves.md"),
    "seed_meter": ("the example meter at full size: cell fill against speed, the paper's against calibrated values "
                   "(issue 46)", "docs/use-the-bean.md"),
    "export_yade": ("the exported clump dropped in Yade beside PyBullet's drops at the same releases (issue 46)",
                    "docs/use-the-bean.md"),
}
TOPICS = [
    ("docs/bean-steel-uncertainty.md", "the bean-steel calibration, its uncertainty, the drop rig's time step"),
    ("docs/diagnosis-rates.md", "how often diagnose is right, what was tried, its cost"),
    ("docs/heap-model.md", "the repose rig: where a heap's time goes, the engine settings its angle rests on"),
    ("docs/bean-bean-information.md", "the bed rigs and what each bean-bean reading pins per CPU-minute"),
    ("docs/waves.md", "history matching in waves: on known answers, small and full-scale heaps, virtual labs"),
    ("docs/photos.md", "the heap-photo reader on scenes it was not written against"),
    ("docs/runs-and-speed.md", "the paper's full-scale bean-bean calibration, fits and the suite's speed"),
    ("docs/use-the-bean.md", "the calibrated bean in a user's world, its export, the example seed meter"),
]


def _short(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list) and all(isinstance(v, (int, float)) for v in value) and len(value) <= 3:
        return "–".join(_short(v) for v in value)
    return str(value)


def headline(bench: str, figures: dict) -> str:
    """The few figures of a row a reader wants (the rest is in the row)."""
    if bench == "verdict_rules":   # first round: named right / confidently wrong, per case and rule
        return "; ".join(f"{k} named {f['first_round']['named_right']}, wrong {f['first_round']['confident_wrong']}"
                         for k, f in figures.items() if k.split(":")[0] in ("bed_vdr", "bed_offset"))
    if bench == "null_candidates":
        s = next(iter(figures["summary"].values()))
        v = ", ".join(f"{k} {n}" for k, n in s["verdicts"].items() if n)
        return (f"{s['trials']} labs: {v}; at null {s['candidates_at_null']}, explaining after "
                f"{s['null_explaining_after']}")
    if bench == "steel_streams" and "shared" in figures:
        sh, dj = figures["shared"], figures.get("disjoint", {})
        return (f"solution sd shared {_short(sh['sd'])} vs disjoint {_short(dj.get('sd'))}; CI coverage "
                f"{_short(sh['coverage_of_others_mean'])} vs {_short(dj.get('coverage_of_others_mean'))}")
    if bench == "steel_streams":
        p = figures["summary"].get("params:bean_steel.restitution", {})
        return f"{len(figures['streams'])} streams: restitution mean {_short(p.get('mean'))} sd {_short(p.get('sd'))}"
    if bench == "bean_bean_tests":
        tenth = ", ".join(f"{k[6:].replace('_', ' ')} {figures[k] if figures[k] else 'unresolved'}"
                          for k in figures if k.startswith("tenth_"))
        return f"run sd {_short(figures['sd'])}; runs for a tenth of the box: {tenth}; {_short(figures['cpu_s_a_run'])} s a run"
    if bench == "effect_cost":
        same = {True: "identical", False: "CHANGED", None: "new effect"}[figures["readings_identical"]]
        before = "" if figures["x_plain_baseline"] is None else f", before {figures['x_plain_baseline']:.2f}x"
        return f"{figures['x_plain_this']:.2f}x a plain run ({_short(figures['this_cpu_s'])} s){before}; readings {same}"
    if bench == "waves_labs":
        shares = ", ".join(f"{k.split('.')[1].replace('_', ' ')} {v:.0%}" for k, v in figures["range_share"].items())
        return f"{shares}; truth kept: {figures['truth_in_set']}; {figures['heaps']} heaps, {figures['wall_min']:.0f} min"
    scalars = [(k, v) for k, v in figures.items() if not isinstance(v, dict)]
    return "; ".join(f"{k} {_short(v)}" for k, v in scalars)


def latest_rows() -> list[dict]:
    """The last row of each (benchmark, part), in file order of first appearance."""
    latest: dict = {}
    for path in sorted(RESULTS.glob("*.jsonl")):
        for line in path.read_text().splitlines():
            if line.strip():
                row = json.loads(line)
                latest[(row["bench"], row["part"])] = row
    return list(latest.values())


def render() -> str:
    lines = ["# Benchmarks", "",
             "Generated by `python -m bench.benchmarks_table` from `bench/results/*.jsonl` (one JSON line per "
             "measurement: commit, date, machine, arguments, figures); do not edit by hand. Each row is the latest "
             "measurement of a benchmark and part; its narrative is under `docs/` (below). Machine: the project's "
             "CI-like machine unless the row says otherwise (x86_64, 2 cores, 24 GiB, no GPU).", "",
             "| benchmark | part | latest figures | target | commit | date |", "| --- | --- | --- | --- | --- | --- |"]
    for row in latest_rows():
        target = TARGETS.get(row["bench"], ("(none stated)", ""))[0]
        src = " (transcribed)" if row.get("transcribed_from") else ""
        lines.append(f"| `{row['bench']}` | {row['part']} | {headline(row['bench'], row['figures'])} | {target} | "
                     f"{row['commit']}{src} | {row['date']} |")
    lines += ["", "## Narrative, by topic", ""]
    lines += [f"- [{path}]({path}): {what}" for path, what in TOPICS]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if BENCHMARKS.md differs from the rows")
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        if OUT.read_text() != text:
            print("BENCHMARKS.md is not what bench/results gives: run python -m bench.benchmarks_table",
                  file=sys.stderr)
            return 1
        return 0
    tmp = OUT.with_suffix(".md.tmp")
    tmp.write_text(text)
    tmp.replace(OUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
