"""The exported bean in another engine (issue 46 item 3): the same free-fall drops in Yade and in PyBullet.

`beancal export --format yade` writes a Yade clump (calibration/use/export.py); this drops it from the paper's
360 mm onto a steel box in Yade (the visco-elastic law with the exported per-pair restitution and friction, no
rolling resistance: see the export's note) at the orientations the drop rig's seeds 0..N-1 release PyBullet's bean
with, and compares the rebounds. The two engines' contact laws differ (an impulse restitution in PyBullet, a
spring-dashpot whose en is exact only for a sphere's central impact in Yade), so the comparison says how far the
coefficients carry, not whether either is right. Needs `yade` on PATH (Debian/Ubuntu: apt-get install yade);
without it the script says so and exits 2.

Usage: python -m bench.bench_export_yade [--drops 20] [--params RESULT.json] [--record]
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

DROP_SCRIPT = '''
import json, sys
CLUMP, (qx, qy, qz, qw), H = sys.argv[-3], json.loads(sys.argv[-2]), float(sys.argv[-1])
exec(open(CLUMP).read())      # one drop a yade process: O.reset() inside a -x script hangs in Yade 2023.02a
O.bodies.append(box(center=(0, 0, -0.005), extents=(0.5, 0.5, 0.005), fixed=True, material=STEEL))
q = Quaternion(qw, qx, qy, qz)
low = min((q * Vector3(*c))[2] - r for c, r in SPHERES_M)
members = list(O.bodies[add_bean((0, 0, H - low), q)].shape.members.keys())
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()], [ip2()],
                             [Law2_ScGeom_ViscElPhys_Basic()]),
             NewtonIntegrator(gravity=(0, 0, -9.81), damping=0.0)]
O.dt = 5e-6                                   # tc / 20
first, best = None, 0.0
while O.time < 2.0:
    O.run(200, True)                          # 1 ms a look: a peak read to 5 um (g dt^2 / 2)
    lowest = min(O.bodies[i].state.pos[2] - O.bodies[i].shape.radius for i in members)
    if first is None and lowest < 1e-4:
        first = O.time
    if first is not None and O.time > first + 0.005:
        best = max(best, lowest)              # the highest rise of the lowest point after the impact
    if first is not None and O.time > first + 0.6:
        break
print("REBOUND_MM", best * 1e3, flush=True)
'''


def release_orientations(n: int) -> list:
    """The drop rig's release quaternions (x, y, z, w) for seeds 0..n-1 (rigs/drop.py draws the phase jitter
    first, then the orientation)."""
    from beans import random_orientation
    out = []
    for seed in range(n):
        rng = np.random.default_rng(seed)
        rng.random()
        out.append(random_orientation(rng))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drops", type=int, default=20)
    ap.add_argument("--params", default=None, help="a beancal result file (default: the paper's calibrated values)")
    ap.add_argument("--record", action="store_true", help="append the result to bench/results/export_yade.jsonl")
    args = ap.parse_args(argv)
    if shutil.which("yade") is None:
        print("yade is not on PATH (apt-get install yade); nothing compared", file=sys.stderr)
        return 2
    from calibration.data.paper import paper_data
    from calibration.use import calibrated_bean
    from calibration.use.export import export
    from rigs import RIGS
    bench = paper_data()["bench"]["drop"]          # the paper's drop: 360 mm, rebound 71 mm
    height_mm, bench_mm = float(bench["drop_height_mm"]), float(bench["rebound_mm"])
    bean = calibrated_bean(args.params)
    quats = release_orientations(args.drops)
    with tempfile.TemporaryDirectory() as tmp:
        export(bean, tmp, ["yade"])
        script = Path(tmp) / "drop.py"
        script.write_text(DROP_SCRIPT)
        t0 = time.perf_counter()
        rebounds = []
        for q in quats:
            done = subprocess.run(["yade", "-j1", "-n", "-x", str(script), str(Path(tmp) / "yade" / "bean_clump.py"),
                                   json.dumps(list(q)), str(height_mm * 1e-3)], capture_output=True, text=True,
                                  stdin=subprocess.DEVNULL, timeout=600)
            line = next((x for x in done.stdout.splitlines() if x.startswith("REBOUND_MM")), None)
            if line is None:
                print(f"yade failed (exit {done.returncode}): {done.stderr[-2000:]}", file=sys.stderr)
                return 1
            rebounds.append(float(line.split()[1]))
        yade_s = time.perf_counter() - t0
    yade = np.array(rebounds)
    from calibration.data.params import load_params
    from calibration.stats.rules import standard_error
    from calibration.data.paper import paper_params
    params = load_params(args.params) if args.params else paper_params()
    t0 = time.perf_counter()
    rig = RIGS["drop"](drop_height_mm=height_mm)
    bullet = np.array([rig.run(params, seed=s).values["rebound_mm"] for s in range(args.drops)])
    bullet_s = time.perf_counter() - t0
    figures = {"yade_mean_mm": float(yade.mean()), "yade_se_mm": standard_error(yade), "pybullet_mean_mm": float(bullet.mean()),
               "pybullet_se_mm": standard_error(bullet), "ratio": float(yade.mean() / bullet.mean()),
               "paired_corr": float(np.corrcoef(yade, bullet)[0, 1]), "yade_s": yade_s, "pybullet_s": bullet_s,
               "bench_mm": bench_mm}
    print(f"{args.drops} drops from {height_mm:g} mm, the same release orientations: Yade {figures['yade_mean_mm']:.1f} "
          f"+- {figures['yade_se_mm']:.1f} mm, PyBullet {figures['pybullet_mean_mm']:.1f} +- "
          f"{figures['pybullet_se_mm']:.1f} mm (bench {bench_mm:g} mm); ratio {figures['ratio']:.2f}, paired correlation "
          f"{figures['paired_corr']:+.2f}; {yade_s:.0f} s in Yade, {bullet_s:.0f} s in PyBullet")
    if args.record:
        from bench.results_log import append_result
        append_result("export_yade", f"drop {height_mm:g} mm", {"drops": args.drops, "params": args.params or "paper"}, figures)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
