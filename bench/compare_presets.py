"""How close is one `beancal reproduce` run to another (the `small-heaps` preset to `paper`, say)?

Joins the side-by-side tables of two report folders (their reproduce.json) by quantity and prints, as Markdown,
the paper's value, each run's value and their difference (second minus first; relative for the calibrated
parameters, as the reports give them), then both runs' wall times.

Usage: python -m bench.compare_presets FIRST_DIR SECOND_DIR
"""
import json
import sys
from pathlib import Path


def load(folder):
    path = Path(folder) / "reproduce.json"
    if not path.is_file():
        sys.exit(f"{path}: no reproduce.json (is the run finished?)")
    return json.loads(path.read_text())


def fmt(x):
    if x is None:
        return "–"
    if isinstance(x, (int, float)):
        return f"{x:.4g}"
    return str(x)


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    a, b = load(argv[0]), load(argv[1])
    rows_b = {r["quantity"]: r for r in b["side_by_side"]}
    name_a, name_b = a.get("preset", "first"), b.get("preset", "second")
    if name_a == name_b:  # two runs of one preset: tell them apart by their folders
        name_a, name_b = Path(argv[0]).name, Path(argv[1]).name
    print(f"| quantity | paper | {name_a} | {name_b} | {name_b} − {name_a} |")
    print("| --- | --- | --- | --- | --- |")
    for r in a["side_by_side"]:
        other = rows_b.get(r["quantity"])
        va, vb = r.get("ours"), other.get("ours") if other else None
        diff = "–"
        if isinstance(va, (int, float)) and isinstance(vb, (int, float)):
            if r.get("difference_kind") == "relative" and va:
                diff = f"{100 * (vb - va) / abs(va):+.1f} %"
            else:
                diff = f"{vb - va:+.4g}"
        print(f"| {r['quantity'].strip()} | {fmt(r.get('paper'))} | {fmt(va)} | {fmt(vb)} | {diff} |")
    print(f"\nwall time: {name_a} {a.get('wall_s', float('nan')) / 60:.1f} min, "
          f"{name_b} {b.get('wall_s', float('nan')) / 60:.1f} min")


if __name__ == "__main__":
    main(sys.argv[1:])
