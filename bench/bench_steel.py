"""Benchmark: wall time of `beancal calibrate steel` at full size (3 x 7 x 10 runs + 3 x 10 verifications).

Runs the command with --jobs 1 and --jobs 2, each with a fresh cache, REPEATS times, and prints the medians and
the 2-job speed-up against the 1-job baseline measured in the same run. Usage: python -m bench.bench_steel [REPEATS]
"""
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
times = {1: [], 2: []}
results = {}
for _ in range(repeats):
    for jobs in (1, 2):
        out = tempfile.mkdtemp(prefix=f"bench-steel-{jobs}-")
        start = time.perf_counter()
        proc = subprocess.run(["beancal", "calibrate", "steel", "--out", out, "--jobs", str(jobs), "--json",
                               "--no-progress"], capture_output=True, text=True)
        times[jobs].append(time.perf_counter() - start)
        if proc.returncode not in (0, 1):
            sys.exit(proc.stderr)
        results[jobs] = json.loads(proc.stdout)["params"]
        shutil.rmtree(out)
print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
for jobs in (1, 2):
    print(f"jobs={jobs}: median {statistics.median(times[jobs]):.1f} s over {repeats} runs "
          f"({', '.join(f'{t:.1f}' for t in times[jobs])})")
print(f"speed-up 2 jobs / 1 job: {statistics.median(times[1]) / statistics.median(times[2]):.2f}x")
print("identical results with 1 and 2 jobs:", results[1] == results[2], results[2])
