"""Benchmark: the drop rig's time-step convergence and cost, and the issue's 10-repeat command.

For dt in (5e-4, 2.5e-4, 1e-4, 5e-5) s: mean rebound over N seeds (e = 0.445, other bean-steel parameters 0) with
its standard error, and the wall time per run relative to dt = 1e-4 s (the default) measured in the same run.
Usage: python -m bench.bench_drop [N]
"""
import statistics
import subprocess
import sys
import time

import numpy as np

from beans import ContactPair, ContactParams
from rigs import DropRig

n = int(sys.argv[1]) if len(sys.argv) > 1 else 30
params = ContactParams(ContactPair(0.5, 0.0, 0.0), ContactPair(0.445, 0.0, 0.0))
rows = {}
for dt in (5e-4, 2.5e-4, 1e-4, 5e-5):
    rig = DropRig(time_step_s=dt)
    start = time.perf_counter()
    values = [rig.run(params, seed=s).values["rebound_mm"] for s in range(n)]
    wall = (time.perf_counter() - start) / n
    rows[dt] = (np.mean(values), np.std(values, ddof=1) / np.sqrt(n), wall)
base = rows[1e-4][2]
print(f"{'dt_s':>8} {'mean rebound_mm':>16} {'s.e.':>6} {'wall/run s':>10} {'cost vs 1e-4':>12}")
for dt, (m, se, w) in rows.items():
    print(f"{dt:>8g} {m:>16.1f} {se:>6.1f} {w:>10.3f} {w / base:>12.2f}")
cmd = ["beancal", "run", "drop", "--set", "bean_steel.restitution=0.445", "--repeats", "10", "--json"]
walls = []
for _ in range(3):
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    walls.append(time.perf_counter() - start)
print(f"`{' '.join(cmd)}`: median {statistics.median(walls):.2f} s over 3 runs ({', '.join(f'{w:.2f}' for w in walls)})")
