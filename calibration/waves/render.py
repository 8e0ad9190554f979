"""Text rendering of a waves calibration (history matching of the bean-bean parameters)."""
from __future__ import annotations

from calibration.bean_bean.problem import FACTORS


def format_waves(r: dict, out) -> str:
    """A waves calibration: each wave's runs and the share of the box left, the set, what the angle pins, the
    point and its verification."""
    v, st = r["verification"], r["set"]
    lines = [f"bean-bean calibration by history matching ({r['preset']} preset, {r['setup']['n_seeds']} beans; bench "
             f"{r['measured_deg']:g} deg, its mean's sd taken as {st['bench_sd_deg']:.2f} deg; cutoff I > {st['cutoff']:g})",
             "", f"  {'wave':>4} {'heaps':>6} {'failed':>6} {'box left':>9} {'emulator sd':>12} {'run sd':>7}"]
    for i, w in enumerate(r["waves"]):
        lines.append(f"  {i + 1:>4} {w['runs']:>6} {w['failed']:>6} {w['fraction']:>8.1%} {w['emulator_sd_max']:>9.2f} deg "
                     f"{w['run_sd']:>5.2f} deg")
    lines.append(f"stopped: {r['stop_reason']}")
    if len(r.get("targets", [])) > 1:
        lines.append("matched jointly (a point must reproduce every one):")
        tests = v.get("tests", {})
        for t in r["targets"]:
            se = "" if t["se"] is None else f" ± {t['se']:.3g} (se, {t['repeats']} replicates)"
            at = tests.get(t["name"])
            check = "" if not at or "mean" not in at else (f"; at the point {at['mean']:.3g} (95 % CI {at['ci95'][0]:.3g}-"
                                                          f"{at['ci95'][1]:.3g}, n {at['n']})")
            lines.append(f"  {t['name']}: measured {t['measured']:.4g}{se}, {t['runs_per_point']} run(s) a point{check}")
    for name, check in r.get("emulator_check", {}).items():
        gp, quad = check["gp"], check["quadratic"]
        if gp["rmse"] is not None:
            q = "cannot be fitted (too few points)" if quad["rmse"] is None else \
                f"a quadratic {quad['rmse']:.3g} ({quad['coverage']:.0%})"
            lines.append(f"emulator check, {name}, each design point left out: GP rmse {gp['rmse']:.3g} "
                         f"({gp['coverage']:.0%} within 2 sd), {q}")
    lines.append(f"not ruled out: {st['fraction']:.1%} of the box; ranges " + ", ".join(
        f"{k.split('.')[1].replace('_', ' ')} {lo:.3g}-{hi:.3g}" for k, (lo, hi) in st["ranges"].items()))
    lines += [f"  {t}" for t in r["identifiability"]["text"]]
    p = r["params"]
    lines.append(f"point ({r['point_rule']}): ({p[FACTORS[0]]:.3f}, {p[FACTORS[1]]:.3f}, {p[FACTORS[2]]:.4f}) -> "
                 f"verification {v['mean']:.2f} ± {v['sd']:.2f} deg (n {v['n']}, 95 % CI {v['ci95'][0]:.2f}-"
                 f"{v['ci95'][1]:.2f}), error {100 * v['relative_error']:.1f} %")
    lines += [f"note: {n}" for n in r["notes"]]
    lines.append(f"{r['runs']} {'heaps' if len(r.get('targets', [])) <= 1 else 'runs'} in {r['wall_s'] / 60:.1f} min; plausible points: {st['points_csv']}; "
                 f"result: {out / 'bean-calibration.json'}")
    return "\n".join(lines)
