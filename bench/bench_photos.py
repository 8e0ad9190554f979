"""Heap photos of varied bench scenes (tests/scenes.py): how far `beancal repose-image` reads from the true flank
angle, how often it says it is uncertain, and the worst error it does not flag; the held-out families (never
looked at while the pipeline was developed) reported apart.

Usage: python -m bench.bench_photos [SCENES_PER_FAMILY] [--brightness-only]   (default 20; one line a family,
then the totals). --brightness-only: the baseline, the paper's method alone (rigs.image.measure_repose_angle,
which never flags), on the same scenes.
"""
import statistics
import sys
import time

from rigs.image import NoHeapError, measure_repose_angle
from rigs.photo import measure_photo
from tests.scenes import FAMILIES, HELD_OUT, scene


def evaluate(family: str, n: int, brightness_only: bool = False) -> dict:
    errors, flagged, unflagged, failed = [], 0, [], 0
    for seed in range(n):
        s = scene(family, seed)
        try:
            result = (dict(measure_repose_angle(s.image), uncertain=False) if brightness_only
                      else measure_photo(s.image))
        except (NoHeapError, ValueError):
            failed += 1
            continue
        error = abs(result["repose_deg"] - s.angle_deg)
        errors.append(error)
        if result["uncertain"]:
            flagged += 1
        else:
            unflagged.append(error)
    return {"family": family, "n": n, "failed": failed, "flagged": flagged,
            "median_error_deg": statistics.median(errors) if errors else None,
            "worst_error_deg": max(errors) if errors else None,
            "worst_unflagged_deg": max(unflagged) if unflagged else None}


def _row(r: dict) -> str:
    def f(v):
        return "-" if v is None else f"{v:.2f}"
    return (f"| {r['family']} | {r['n']} | {r['failed']} | {r['flagged']} ({100 * r['flagged'] / r['n']:.0f} %) | "
            f"{f(r['median_error_deg'])} | {f(r['worst_error_deg'])} | {f(r['worst_unflagged_deg'])} |")


def main(n: int, brightness_only: bool = False) -> None:
    start = time.perf_counter()
    print("| family | scenes | no answer | flagged uncertain | median error deg | worst deg | worst unflagged deg |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for group in ([f for f in FAMILIES if f not in HELD_OUT], list(HELD_OUT)):
        rows = [evaluate(f, n, brightness_only) for f in group]
        for r in rows:
            print(_row(r), flush=True)
        unflagged = [r["worst_unflagged_deg"] for r in rows if r["worst_unflagged_deg"] is not None]
        print(f"| **{'held out' if group[0] in HELD_OUT else 'development'}** | {n * len(rows)} | "
              f"{sum(r['failed'] for r in rows)} | {sum(r['flagged'] for r in rows)} | "
              f"{statistics.median(r['median_error_deg'] for r in rows if r['median_error_deg'] is not None):.2f} | "
              f"{max(r['worst_error_deg'] for r in rows if r['worst_error_deg'] is not None):.2f} | "
              f"{f'{max(unflagged):.2f}' if unflagged else '-'} |")
    print(f"wall {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    numbers = [a for a in sys.argv[1:] if a.isdigit()]
    main(int(numbers[0]) if numbers else 20, "--brightness-only" in sys.argv)
