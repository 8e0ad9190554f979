"""Benchmark: how much photographing a heap from several azimuths cuts the run-to-run scatter of its angle.

Each run uses the rig's ``image_views`` (default 4: azimuths 0, 45, 90, 135 deg; each view sees two flanks).
From the per-view angles in each run's metadata this prints, over the seeds: the scatter (sd) of the angle a
single photo gives (view 0, the paper's method), of the mean of 2 views (0 and 90 deg) and of all views; the
spread of the views about their own heap's mean (what averaging removes); and the repeats a 95 % confidence
interval of +-0.5 deg on the mean angle needs with each, (1.96 sd / 0.5)^2.

Usage: python -m bench.bench_repose_views [--n 300] [--seeds 12] [--jobs 2] [--set KEY=VALUE ...]
"""
import argparse
import math

import numpy as np
from joblib import Parallel, delayed

STEEL = {"bean_steel.restitution": "0.4826", "bean_steel.static_friction": "0.4490",
         "bean_steel.rolling_friction": "0.0715"}


def one(n, seed, overrides):
    from calibration.data.setups import build
    rig, params = build("repose", {**STEEL, "n_seeds": str(n), **overrides})
    obs = rig.run(params, seed=seed)
    if not obs.ok:
        return seed, None, None, obs.reason
    image = [float(np.mean(f)) for f in obs.metadata["image_flanks_deg"]]
    particles = [float(np.mean(f)) for f in obs.metadata["particle_flanks_deg"]]
    return seed, image, particles, obs.metadata.get("wall_s")


def summary(label, per_run):
    views = np.array(per_run)                     # runs x views
    k = views.shape[1]
    rows = [("1 view (the paper's photo)", views[:, 0])]
    if k >= 4 and k % 2 == 0:
        rows.append(("2 views, 90 deg apart", views[:, [0, k // 2]].mean(axis=1)))
    rows.append((f"{k} views", views.mean(axis=1)))
    # pooled within-heap sd: sum of squared deviations from each heap's own mean over n (k - 1) degrees of freedom
    dev = views - views.mean(axis=1, keepdims=True)
    within = math.sqrt((dev ** 2).sum() / (len(views) * (k - 1))) if k > 1 else float("nan")
    print(f"{label}: spread of single views about their heap's mean {within:.2f} deg")
    print(f"  {'estimate':28} {'mean deg':>9} {'sd deg':>7} {'repeats for +-0.5 deg':>22}")
    for name, a in rows:
        sd = a.std(ddof=1)
        print(f"  {name:28} {a.mean():9.2f} {sd:7.2f} {math.ceil((1.96 * sd / 0.5) ** 2):22d}")


ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=300)
ap.add_argument("--seeds", type=int, default=12)
ap.add_argument("--jobs", type=int, default=2)
ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
args = ap.parse_args()
overrides = dict(s.split("=", 1) for s in args.set)
out = Parallel(n_jobs=args.jobs)(delayed(one)(args.n, s, overrides) for s in range(args.seeds))
ok = [r for r in out if r[1] is not None]
print(f"{args.n} beans, seeds 0..{args.seeds - 1}, {len(ok)} ok, settings {overrides or 'defaults'}")
for r in out:
    if r[1] is None:
        print(f"  seed {r[0]} failed: {r[3]}")
summary("image angle", [r[1] for r in ok])
summary("particle angle", [r[2] for r in ok])
print("median wall per run %.1f s" % float(np.median([r[3] for r in ok])))
