"""Benchmark: one repose run by phase (wall and simulated seconds, bean-steps per second) and the angle.

Parameters: the paper's bean-bean values (0.39, 0.53, 0.092) with the bean-steel values of our own steel
calibration (0.4826, 0.4490, 0.0715; docs/heap-model.md), unless --paper-steel is given.

Usage: python -m bench.bench_repose [--n N] [--diameter-mm D] [--dt S] [--seeds 0,1,2] [--set KEY=VALUE ...]
Each seed is one run; the table gives per-run numbers and the medians.
"""
import argparse
import statistics
import time

from calibration.data.setups import build

STEEL_CALIBRATED = {"bean_steel.restitution": "0.4826", "bean_steel.static_friction": "0.4490",
                    "bean_steel.rolling_friction": "0.0715"}

ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=1000)
ap.add_argument("--diameter-mm", type=float, default=36.0)
ap.add_argument("--dt", type=float, default=None)
ap.add_argument("--seeds", default="0")
ap.add_argument("--paper-steel", action="store_true")
ap.add_argument("--set", action="append", default=[])
args = ap.parse_args()

assign = {} if args.paper_steel else dict(STEEL_CALIBRATED)
assign.update({"n_seeds": str(args.n), "cylinder_diameter_mm": str(args.diameter_mm)})
if args.dt:
    assign["time_step_s"] = str(args.dt)
for kv in args.set:
    k, v = kv.split("=", 1)
    assign[k] = v
rig, params = build("repose", assign)
print(f"repose bench: n={rig.n_seeds} D={rig.cylinder_diameter_mm} mm dt={rig.time_step_s} s "
      f"lift {rig.lift_speed_mm_s} mm/s; params {params.as_dict()}")
rows = []
for seed in [int(s) for s in args.seeds.split(",")]:
    start = time.perf_counter()
    obs = rig.run(params, seed=seed)
    wall = time.perf_counter() - start
    if not obs.ok:
        print(f"seed {seed}: FAILED: {obs.reason} ({wall:.1f} s)")
        continue
    ph = obs.metadata["phases"]
    sim = sum(p["simulated_s"] for p in ph.values())
    stepping = sum(p["wall_s"] for k, p in ph.items() if p["simulated_s"] > 0)
    bean_steps = rig.n_seeds * sim / rig.time_step_s
    rows.append((wall, obs.values["repose_deg"], obs.values["repose_particles_deg"]))
    print(f"seed {seed}: repose {obs.values['repose_deg']:.2f} deg (particles {obs.values['repose_particles_deg']:.2f}),"
          f" height {obs.values['heap_height_mm']:.1f} mm, radius {obs.values['heap_radius_mm']:.1f} mm, "
          f"off floor {obs.values['beans_off_floor']:.0f}; wall {wall:.1f} s")
    for name, p in ph.items():
        rate = f", {p['simulated_s'] / p['wall_s']:.4f} sim s / wall s" if p["simulated_s"] else ""
        print(f"    {name:9s} wall {p['wall_s']:7.1f} s  simulated {p['simulated_s']:5.2f} s{rate}")
    print(f"    total simulated {sim:.2f} s; {sim / stepping:.4f} sim s per stepping wall s; "
          f"{bean_steps / stepping:,.0f} bean-steps/s; column {obs.metadata['fill_column_mm']:.0f} mm")
if rows:
    print(f"median over {len(rows)}: wall {statistics.median(r[0] for r in rows):.1f} s, repose "
          f"{statistics.median(r[1] for r in rows):.2f} deg, particles {statistics.median(r[2] for r in rows):.2f} deg")
