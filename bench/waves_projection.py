"""What the waves' own rule can rule out with a set of readings: a linear projection of each bean-bean range.

Issue 28 item 5 asks whether the joint waves halve each bean-bean range. ``bench/information_projection.py``
answers with Fisher information (every reading pooled into one 95 % ellipsoid, the lab's mean known exactly, no
emulator error): that projected the halving met at 27 heaps. The waves keep a point unless one reading rules it
out on its own (calibration.stats.history_matching: the largest implausibility over the targets, cutoff
``IMPLAUSIBILITY_CUTOFF``), and each reading's denominator holds the lab's error and the emulator's. This
projects that rule: with responses linear in the coded parameters (x in [-1, 1] over the box, slope = main
effect / 2), the set is the box cut by one slab a reading,

    |b_i . (x - x_truth)| <= cutoff sqrt(V_obs,i + V_em,i),
    V_obs = (run sd^2 + lab noise^2) / lab replicates,   V_em = run sd^2 / runs a point x p / N,

V_em being a least-squares emulator's average predictive variance (the hat matrix's trace p over N points; p = 10
for a quadratic in three parameters), and each parameter's range is found by linear programming. A linear
response is a crude stand-in for the waves' emulators; the waves on virtual labs are the test, this says why they
come out as they do and what would change it.

With ``--tests FILE.json ...`` (bench/bench_bean_bean_tests.py's outputs) each design there is a reading too, named
"RIG READING [design]" (its change across each parameter's box and its pooled run sd), and the sets with the bed
roll and the chosen sled are added (issue 44 item 3).

Usage: python -m bench.waves_projection [--effects bench/data/observable_effects_2026-12-18.json]
       [--tests bench/data/bean_bean_tests_2026-12-24.json bench/data/bean_bean_rolls_2026-12-25.json]
       [--truth 0.45,0.50,0.10] [--points 23 50 100]
       [--run-sd bed_slide=5.5]
"""
import argparse
import json
from pathlib import Path

import numpy as np
from scipy.optimize import linprog

from bench.waves_lab import BED_TESTS
from calibration.bean_bean.problem import FACTORS
from calibration.bench_tests import waves_rigs
from calibration.diagnosis.fakelab import DEFAULT_NOISE
from calibration.stats.rules import IMPLAUSIBILITY_CUTOFF
from calibration.waves.calibrate import ascent_box

QUADRATIC_TERMS = 10  # 1 + 3 linear + 3 squares + 3 interactions
# Lab replicates a rig: the labs' (bench/waves_lab.py; heaps and silos 10). The model's runs a point: the waves'
# defaults, bench_tests.waves_rigs.
LAB_REPLICATES = {"repose": 10, "hopper": 10, **{rig: reps for rig, (_, reps) in BED_TESTS.items()}}
HEAP = ["repose repose_deg", "repose bulk_density_kg_m3", "repose lift_90_out_mm", "repose heap_height_mm"]
SETS = {
    "the angle alone": ["repose repose_deg"],
    "four heap readings": HEAP,
    "four heap readings + aimed bed drop": [*HEAP, "bed_drop rebound_mm"],
    "... + the silo (flow, discharge time, retained)": [*HEAP, "bed_drop rebound_mm", "hopper flow_rate_g_s",
                                                         "hopper discharge_time_s", "hopper beans_retained"],
    "... + a 12-bean sled on a bean bed": [*HEAP, "bed_drop rebound_mm", "bed_slide slide_angle_deg"],
    "... + a sled scattering a third as much": [*HEAP, "bed_drop rebound_mm", "bed_slide slide_angle_deg/3"],
}


def design_readings(path: Path) -> dict:
    """bench_bean_bean_tests' designs as readings {"RIG READING [design]": {effects, run_sd, log}}."""
    out = {}
    for design, row in json.loads(Path(path).read_text()).items():
        effects = [row["parameters"][f]["effect"] for f in FACTORS]
        out[f"{row['rig']} {row['reading']} [{design}]"] = {"effects": effects, "run_sd": row["pooled_sd"],
                                                            "log": row["log_scale"]}
    return out


def design_sets(readings: dict) -> dict:
    """The sets a bench_bean_bean_tests file adds: the bed roll, then each sled design, on top of the heap and
    the aimed bed drop."""
    base = [*HEAP, "bed_drop rebound_mm"]
    rolls = [k for k in readings if k.startswith("bed_roll roll_time_s [bed_roll 35")]
    sleds = [k for k in readings if k.startswith("bed_slide ")]
    out = {}
    for roll in rolls:
        out[f"... + {roll.split('[')[1][:-1]}"] = [*base, roll]
        for sled in sleds:
            out[f"... + {roll.split('[')[1][:-1]} + {sled.split('[')[1][:-1]}"] = [*base, roll, sled]
    return out


def shrunk(name: str) -> tuple[str, float]:
    """("RIG READING [design]", the factor its scatter is divided by): a name ending "/3" is the reading with a third
    of its scatter (a design's own "/", as in "2 deg/s", is part of its name)."""
    base, _, shrink = name.rpartition("/")
    try:
        return base, float(shrink)
    except ValueError:
        return name, 1.0


def slab(reading: dict, name: str, points: int, lab_exact: bool = False) -> tuple[np.ndarray, float]:
    """(slope in coded units, half-width) of one reading's slab."""
    name, shrink = shrunk(name)
    rig, obs = name.split()[:2]
    sd = reading["run_sd"] / shrink
    n_lab, per_point = LAB_REPLICATES[rig], waves_rigs()[rig]
    v_obs = 0.0 if lab_exact else (sd ** 2 + DEFAULT_NOISE.get(obs, 0.0) ** 2) / n_lab
    v_em = sd ** 2 / per_point * QUADRATIC_TERMS / points
    return np.asarray(reading["effects"], float) / 2, IMPLAUSIBILITY_CUTOFF * np.sqrt(v_obs + v_em)


def ranges(readings: dict, names: list, truth: np.ndarray, points: int, lab_exact: bool = False) -> np.ndarray:
    """Each parameter's range in the projected set, as a share of its box."""
    A, b = [], []
    for name in names:
        slope, half = slab(readings[shrunk(name)[0]], name, points, lab_exact)
        A += [slope, -slope]
        b += [half + slope @ truth, half - slope @ truth]
    out = []
    for j in range(len(truth)):
        c = np.zeros(len(truth))
        c[j] = 1.0
        lo = linprog(c, A_ub=A, b_ub=b, bounds=[(-1, 1)] * len(truth)).fun
        hi = -linprog(-c, A_ub=A, b_ub=b, bounds=[(-1, 1)] * len(truth)).fun
        out.append((hi - lo) / 2)
    return np.array(out)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--effects", default=str(Path(__file__).parent / "data" / "observable_effects_2026-12-18.json"))
    parser.add_argument("--tests", default=None, nargs="+", metavar="FILE.json",
                        help="bench_bean_bean_tests' JSONs: their designs as readings (a later file's design of the "
                             "same name replaces an earlier's)")
    parser.add_argument("--truth", default="0.45,0.50,0.10", help="the lab's bean-bean e, mu_s, mu_r")
    parser.add_argument("--points", type=int, nargs="+", default=[23, 50, 100], help="heaps the waves emulate from")
    parser.add_argument("--run-sd", action="append", default=[], metavar="RIG=SD",
                        help="one run's sd of every reading of RIG, in its unit (log for a log-scale reading), in place "
                             "of the files' (e.g. bed_slide=5.5, the sled's as lab 1's waves pooled it)")
    args = parser.parse_args()
    table = json.loads(Path(args.effects).read_text())
    sets = dict(SETS)
    if args.tests:
        extra = {}
        for path in args.tests:
            extra.update(design_readings(Path(path)))
        table["readings"].update(extra)
        sets.update(design_sets(extra))
    for item in args.run_sd:
        rig, _, sd = item.partition("=")
        hits = [k for k in table["readings"] if k.split()[0] == rig]
        if not hits or not sd:
            parser.error(f"--run-sd {item!r}: give RIG=SD with RIG one of "
                         f"{', '.join(sorted({k.split()[0] for k in table['readings']}))}")
        for k in hits:
            table["readings"][k]["run_sd"] = float(sd)
    box = ascent_box()
    truth = np.array([float(v) for v in args.truth.split(",")])
    coded = 2 * (truth - box[:, 0]) / (box[:, 1] - box[:, 0]) - 1
    short = [f.split(".")[1].replace("_", " ") for f in table["factors"]]
    print(f"truth {tuple(truth.tolist())} (coded {tuple(np.round(coded, 2).tolist())}); cutoff {IMPLAUSIBILITY_CUTOFF}; "
          f"emulator variance run sd^2 x {QUADRATIC_TERMS} / N")
    print("| readings | N | " + " | ".join(short) + " | the same, lab means exact |")
    print("| --- | ---: | " + " | ".join("---:" for _ in short) + " | --- |")
    for label, names in sets.items():
        for n in args.points:
            r = ranges(table["readings"], names, coded, n)
            exact = ranges(table["readings"], names, coded, n, lab_exact=True)
            print(f"| {label} | {n} | " + " | ".join(f"{v:.0%}" for v in r) + " | "
                  + ", ".join(f"{v:.0%}" for v in exact) + " |")


if __name__ == "__main__":
    main()
