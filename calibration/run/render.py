"""Text renderings of runs: one rig's repeats (``beancal run``) and a sweep's per-point summary.

Functions take results' JSON forms (dicts) and return text; nothing here computes a number that is not in the
result."""
from __future__ import annotations


def format_run_table(summary: dict) -> str:
    """The repeats of one rig: a row per seed, then mean and sd."""
    names = list(summary["observables"])
    lines = [f"{summary['rig']} test, {len(summary['seeds'])} repeats (beancal {summary['version']})"]
    setup = {k: v for k, v in summary["setup"].items() if k != "bean"}
    lines.append("setup:  " + ", ".join(f"{k}={v}" for k, v in setup.items()))
    lines.append("params: " + ", ".join(f"{k}={v:g}" for k, v in summary["params"].items()))
    header = f"{'seed':>6}  " + "  ".join(f"{n:>16}" for n in names)
    lines += [header, "-" * len(header)]
    for i, seed in enumerate(summary["seeds"]):
        cells = []
        for n in names:
            v = summary["observables"][n]["values"][i]
            cells.append(f"{v:16.4f}" if v is not None else f"{'failed':>16}")
        lines.append(f"{seed:>6}  " + "  ".join(cells))
    lines.append("-" * len(header))
    for stat in ("mean", "std"):
        cells = []
        for n in names:
            v = summary["observables"][n][stat]
            cells.append(f"{v:16.4f}" if v is not None else f"{'-':>16}")
        lines.append(f"{stat:>6}  " + "  ".join(cells))
    for f in summary["failures"]:
        lines.append(f"seed {f['seed']} failed: {f['reason']}")
    for seed, phases in zip(summary["seeds"], summary.get("phases", [])):
        if phases:
            lines.append(f"seed {seed} phases (simulated / wall s): " + ", ".join(
                f"{name} {p['simulated_s']:.2f} / {p['wall_s']:.1f}" for name, p in phases.items()))
    return "\n".join(lines)

def format_sweep(summary: dict, observables) -> str:
    """A sweep's per-point summary: a row per point, mean ± sd of each observable."""
    lines = [f"{summary['rig']} sweep: {summary['runs']} runs ({summary['computed']} computed, "
             f"{summary['cached']} from cache, {summary['failed']} failed) -> {summary['out']}"]
    keys = list(summary["points"][0]["values"]) if summary["points"] else []
    header = "  ".join([f"{k:>26}" for k in keys] + [f"{'ok/failed':>9}"] + [f"{n + ' mean ± sd':>30}" for n in observables])
    lines += [header, "-" * len(header)]
    for p in summary["points"]:
        cells = [f"{p['values'][k]:>26.6g}" for k in keys] + [f"{p['ok']:>4}/{p['failed']:<4}"]
        for n in observables:
            m, s = p[n]["mean"], p[n]["std"]
            cells.append(f"{m:>19.4f} ± {s:<8.4f}" if m is not None and s is not None
                         else f"{(f'{m:.4f}' if m is not None else '-'):>30}")
        lines.append("  ".join(cells))
    for reason, count in summary["failure_reasons"].items():
        lines.append(f"failed x{count}: {reason}")
    return "\n".join(lines)
