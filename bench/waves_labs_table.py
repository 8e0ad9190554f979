"""Issue 28 item 5's table over virtual labs: the JSONs of ``bench_waves_virtual_lab --out`` side by side.

For each lab: its truth, whether the truth is in each set, each bean-bean parameter's range as a share of the box
with every chosen reading and test (the joint waves) and with the angle alone, their ratio (the target: <= 0.50),
and the joint calibration's runs and wall time. The last row counts the labs that meet each part of the target.

Usage: python -m bench.waves_labs_table LAB.json [LAB.json ...]
"""
import argparse
import json

from calibration.bean_bean.problem import FACTORS

HALVING = 0.50  # issue 28 item 5: each range <= 50 % of its heap-only range


def lab_row(results: dict) -> dict | None:
    """The lab's joint and angle-alone runs compared; None until both are in the file."""
    runs = results["runs"]
    alone = runs.get("the angle alone")
    joint = next((r for label, r in runs.items() if label != "the angle alone"), None)
    if alone is None or joint is None:
        return None
    ratio = {k: joint["range_share"][k] / alone["range_share"][k] if alone["range_share"][k] > 0 else float("inf")
             for k in FACTORS}
    return {"lab": results["lab_seed"], "truth": [results["truth"][k] for k in FACTORS],
            "kept": joint["truth_in_set"] and alone["truth_in_set"], "joint": joint, "alone": alone, "ratio": ratio,
            "halved": all(r <= HALVING for r in ratio.values())}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("files", nargs="+")
    args = parser.parse_args()
    rows = []
    for f in args.files:
        with open(f) as fh:
            row = lab_row(json.load(fh))
        if row is None:
            print(f"{f}: not finished (both runs are needed)")
            continue
        rows.append(row)
    short = [k.split(".")[1].replace("_", " ") for k in FACTORS]
    print("| lab | truth (e, mu_s, mu_r) | truth kept (joint, alone) | box left (joint / alone) | "
          + " | ".join(f"{s}: joint / alone = ratio" for s in short) + " | joint runs, wall |")
    print("| --- | --- | --- | --- | " + " | ".join("---" for _ in short) + " | --- |")
    for r in rows:
        j, a = r["joint"], r["alone"]
        cells = [f"{j['range_share'][k]:.0%} / {a['range_share'][k]:.0%} = {r['ratio'][k]:.2f}" for k in FACTORS]
        print(f"| {r['lab']} | ({', '.join(f'{v:.3g}' for v in r['truth'])}) | "
              f"{'yes' if j['truth_in_set'] else 'NO'}, {'yes' if a['truth_in_set'] else 'NO'} | "
              f"{j['fraction']:.0%} / {a['fraction']:.0%} | " + " | ".join(cells)
              + f" | {j['runs']}, {j['wall_s'] / 60:.0f} min |")
    if rows:
        per = [sum(r["ratio"][k] <= HALVING for r in rows) for k in FACTORS]
        print(f"\ntruth kept in {sum(r['kept'] for r in rows)}/{len(rows)} labs; every range halved in "
              f"{sum(r['halved'] for r in rows)}/{len(rows)}; by parameter: "
              + ", ".join(f"{s} {n}/{len(rows)}" for s, n in zip(short, per)))


if __name__ == "__main__":
    main()
