"""What each bean-bean bench design tells of each bean-bean parameter per CPU-minute (issue 44, items 1-3).

For each design (a rig, its setup, its measured reading) at the default 12-sphere bean and full scale: ``--runs``
seeded runs at the ascent box's centre and at each end of each parameter's box (the others at the centre; the
lab's bean-steel values), all from one seed list so that a change of parameter sees the same beds and releases.
Per design: the reading's sd at the centre (on the scale every statistic uses, rigs.log_scale), its change across
each parameter's box, that change in run sds, the runs that tell a tenth of the box apart at 95 %
(2 (10 x 1.96 x sd / effect)^2, the registry's ``Information`` rule; only where the change is resolved, more than 2
se), the median CPU a run and so the information per CPU-minute, (effect / sd)^2 per minute.

Designs (DESIGNS): the bed roll (rig bed_roll) at 35 deg timed over 30-150 mm, and at 45 deg; sleds on a bed (rig
bed_slide, 10 deg/s unless named): the 12-bean grid the virtual labs used until 2026-12-24, and three to six beans in a line down the slope or
abreast across it (Kaliniewicz et al. 2018's three-kernel units), their long axes along or across the slope, the
slide confirmed over 1, 5 or 10 mm, on a hand-glued or aligned bed. The sled targets (issue 44 item 2): an onset sd
<= 1.8 deg (a third of the 12-bean sled's 5.4) and a response >= 10 deg across static friction's box.

Usage: python -m bench.bench_bean_bean_tests [--runs 10] [--jobs 2] [--designs "A;B"] [--cache DIR] [--out FILE]
       [--record]
"""
from __future__ import annotations

import argparse
import math

import numpy as np

from beans import ContactPair, ContactParams
from beans.atomic import write_atomically
from calibration.bean_bean.problem import FACTORS
from calibration.data.jsonio import dumps
from calibration.data.setups import build_rig
from calibration.run.runner import Runner, RunSpec
from calibration.waves.calibrate import ascent_box
from rigs import log_scale

STEEL = ContactPair(0.445, 0.452, 0.091)  # the virtual labs' bean-steel values (bench/waves_lab.py)
SLED = {"bed_size_mm": 60.0, "max_angle_deg": 75.0, "tilt_rate_deg_s": 10.0}
OLD_SLED = {**SLED, "sled_layout": "grid", "sled_axis": "across", "confirm_mm": 1.0}  # the rig's before 2026-12-24


def _sled(**keys) -> tuple:
    return ("bed_slide", {**SLED, **keys}, "slide_angle_deg")


DESIGNS = {  # name -> (rig, setup, reading); every sled key given, whatever the rig's defaults
    # The roll timed over its first 30-150 mm (150 mm: the default until 2026-12-25, rows "bed_roll 35 deg" and
    # "bed_roll 45 deg" in bench/results/bean_bean_tests.jsonl).
    "bed_roll 35 deg, 40 mm (the default)": ("bed_roll", {"run_mm": 40.0}, "roll_time_s"),
    "bed_roll 35 deg, 30 mm": ("bed_roll", {"run_mm": 30.0}, "roll_time_s"),
    "bed_roll 35 deg, 60 mm": ("bed_roll", {"run_mm": 60.0}, "roll_time_s"),
    "bed_roll 35 deg, 90 mm": ("bed_roll", {"run_mm": 90.0}, "roll_time_s"),
    "bed_roll 35 deg, 150 mm": ("bed_roll", {"run_mm": 150.0}, "roll_time_s"),
    "bed_roll 45 deg, 150 mm": ("bed_roll", {"incline_deg": 45.0, "run_mm": 150.0}, "roll_time_s"),
    "sled 12 beans in a grid (the lab's until 2026-12-24)": ("bed_slide", {**OLD_SLED, "n_beans": 12},
                                                             "slide_angle_deg"),
    "sled 3 in a line, along, 5 mm (the default)": _sled(n_beans=3, sled_layout="line", sled_axis="along",
                                                         confirm_mm=5.0),
    "sled 3 in a line, along, 1 mm": _sled(n_beans=3, sled_layout="line", sled_axis="along", confirm_mm=1.0),
    "sled 3 in a line, across, 1 mm": _sled(n_beans=3, sled_layout="line", sled_axis="across", confirm_mm=1.0),
    "sled 3 abreast, along, 5 mm": _sled(n_beans=3, sled_layout="abreast", sled_axis="along", confirm_mm=5.0),
    "sled 3 abreast, across, 5 mm": _sled(n_beans=3, sled_layout="abreast", sled_axis="across", confirm_mm=5.0),
    "sled 3 in a line, along, 1 mm, aligned bed": _sled(n_beans=3, sled_layout="line", sled_axis="along",
                                                        confirm_mm=1.0, bed_pattern="aligned"),
    "sled 3 in a line, along, 1 mm, 2 deg/s": _sled(n_beans=3, sled_layout="line", sled_axis="along",
                                                    confirm_mm=1.0, tilt_rate_deg_s=2.0),
    "sled 3 in a line, along, 10 mm, 80 mm bed": _sled(n_beans=3, sled_layout="line", sled_axis="along",
                                                       confirm_mm=10.0, bed_size_mm=80.0),
    "sled 4 in a line, along, 5 mm, 80 mm bed": _sled(n_beans=4, sled_layout="line", sled_axis="along",
                                                      confirm_mm=5.0, bed_size_mm=80.0),
    "sled 6 in a line, along, 1 mm, aligned 90 mm bed": _sled(n_beans=6, sled_layout="line", sled_axis="along",
                                                              confirm_mm=1.0, bed_pattern="aligned",
                                                              bed_size_mm=90.0),
}
SEED0 = 44000


def points() -> dict[str, ContactParams]:
    """The box's centre and each parameter's two ends (the others at the centre)."""
    box = ascent_box()
    centre = box.mean(axis=1)
    out = {"centre": ContactParams(ContactPair(*centre), STEEL)}
    for i, name in enumerate(FACTORS):
        for end, value in (("low", box[i, 0]), ("high", box[i, 1])):
            v = centre.copy()
            v[i] = value
            out[f"{name} {end}"] = ContactParams(ContactPair(*v), STEEL)
    return out


def measure(name: str, runner: Runner, runs: int) -> dict:
    rig_name, setup, reading = DESIGNS[name]
    rig = build_rig(rig_name, setup)
    scale = np.log if log_scale(reading) else (lambda x: np.asarray(x, float))
    values, walls, failed = {}, [], {}
    for label, params in points().items():
        obs = runner.run([RunSpec.of(rig, params, SEED0 + i) for i in range(runs)], label=f"{name}, {label}")
        ok = [o for o in obs.observations if o.ok]
        values[label] = scale([o.values[reading] for o in ok])
        walls += [o.metadata["wall_s"] for o in ok if "wall_s" in o.metadata]
        failed[label] = [o.reason for o in obs.observations if not o.ok]
    centre = values["centre"]
    sd_pooled = float(np.sqrt(np.mean([np.var(v, ddof=1) for v in values.values() if len(v) > 1])))
    cpu = float(np.median(walls)) if walls else None
    row = {"rig": rig_name, "setup": rig.setup(), "reading": reading, "log_scale": log_scale(reading),
           "runs": runs, "centre_mean": float(np.mean(centre)), "centre_sd": float(np.std(centre, ddof=1)),
           "pooled_sd": sd_pooled, "cpu_s_a_run": cpu, "failed": {k: len(v) for k, v in failed.items() if v},
           "failure_reasons": sorted({r[:80] for v in failed.values() for r in v}), "parameters": {}}
    for factor in FACTORS:
        lo, hi = values[f"{factor} low"], values[f"{factor} high"]
        effect = float(np.mean(hi) - np.mean(lo))
        se = sd_pooled * math.sqrt(1 / max(len(lo), 1) + 1 / max(len(hi), 1))
        resolved = abs(effect) > 2 * se
        row["parameters"][factor] = {
            "effect": effect, "effect_in_sd": effect / sd_pooled, "resolved": bool(resolved),
            "runs_for_a_tenth": math.ceil(2 * (10 * 1.96 * sd_pooled / effect) ** 2) if resolved else None,
            "information_per_cpu_min": (effect / sd_pooled) ** 2 * 60 / cpu if cpu else None}
    return row


def render(name: str, row: dict) -> str:
    unit = "log" if row["log_scale"] else ""
    lines = [f"{name}: {row['reading']} at the centre {row['centre_mean']:.4g} {unit}, sd {row['centre_sd']:.3g} "
             f"(pooled {row['pooled_sd']:.3g}), {row['cpu_s_a_run']:.2f} s a run, failed {row['failed'] or 'none'}"]
    for factor, p in row["parameters"].items():
        tenth = p["runs_for_a_tenth"] if p["runs_for_a_tenth"] else "unresolved"
        lines.append(f"  {factor:28s} effect {p['effect']:+.3g} = {p['effect_in_sd']:+.2f} sd; runs for a tenth "
                     f"{tenth}; information a CPU-minute {p['information_per_cpu_min']:.3g}")
    return "\n".join(lines)


def markdown(rows: dict) -> str:
    """The designs as the table docs/bean-bean-information.md shows."""
    short = {f: f.split(".")[1].replace("_", " ") for f in FACTORS}
    head = ("| design | reading | run sd | " + " | ".join(f"change across {short[f]}'s box" for f in FACTORS)
            + " | runs for a tenth (" + ", ".join(short[f] for f in FACTORS) + ") | CPU s a run | failed |")
    lines = [head, "| --- | --- | ---: | " + " | ".join("---:" for _ in FACTORS) + " | --- | ---: | ---: |"]
    for name, row in rows.items():
        unit = " (log)" if row["log_scale"] else " deg"
        tenth = ", ".join(str(p["runs_for_a_tenth"] or "-") for p in row["parameters"].values())
        lines.append(f"| {name} | {row['reading']} | {row['pooled_sd']:.3g}{unit} | "
                     + " | ".join(f"{p['effect']:+.3g} ({p['effect_in_sd']:+.1f} sd)" for p in row["parameters"].values())
                     + f" | {tenth} | {row['cpu_s_a_run']:.2f} | {sum(row['failed'].values())} of {7 * row['runs']} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="seeded runs a point (7 points a design)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--designs", default=";".join(DESIGNS), help="separated by semicolons, of: " + "; ".join(DESIGNS))
    parser.add_argument("--cache", default="/work/runs/bean-bean-tests-cache")
    parser.add_argument("--out", default=None, help="JSON of every design's figures")
    parser.add_argument("--markdown", nargs="+", default=None, metavar="FILE.json",
                        help="print the designs of these --out files as a markdown table, run nothing")
    parser.add_argument("--record", action="store_true", help="append the figures to bench/results/bean_bean_tests.jsonl")
    args = parser.parse_args(argv)
    if args.markdown:
        import json
        rows = {}
        for path in args.markdown:
            rows.update(json.loads(open(path).read()))
        print(markdown(rows))
        return 0
    names = [n.strip() for n in args.designs.split(";")]
    unknown = [n for n in names if n not in DESIGNS]
    if unknown:
        parser.error(f"--designs: unknown {unknown}; known: {', '.join(DESIGNS)}")
    runner = Runner(args.cache, jobs=args.jobs)
    out = {}
    for name in names:
        out[name] = measure(name, runner, args.runs)
        print(render(name, out[name]), flush=True)
        if args.out:
            write_atomically(args.out, dumps(out))
    if args.record:
        from bench.results_log import append_result
        for name, row in out.items():
            figures = {"sd": row["pooled_sd"], "cpu_s_a_run": row["cpu_s_a_run"],
                       **{f"tenth_{f.split('.')[1]}": p["runs_for_a_tenth"] for f, p in row["parameters"].items()},
                       **{f"effect_{f.split('.')[1]}": p["effect"] for f, p in row["parameters"].items()}}
            append_result("bean_bean_tests", name, {"runs": args.runs, "seed0": SEED0}, figures)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
