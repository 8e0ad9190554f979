"""Where to measure next when two effects explain the data about equally well.

Both leading candidates, each with its own recalibrated parameters, are simulated at the ends of the range of
each condition variable a bench can set (``CONDITION_SPANS``: what a lab can plausibly run); the conditions where
their predictions differ most are the ones that tell them apart.
"""
from __future__ import annotations

import numpy as np

from beans import ContactParams
from calibration.diagnosis.measurements import MEASURED_OBSERVABLES, Condition, MeasurementSet
from calibration.diagnosis.simulate import simulate_conditions
from calibration.runner import Runner

# Condition variables a bench can set, with the range a lab can plausibly run (mm, deg, deg/s). Drops from 20 mm:
# there a reading offset is most of the rebound, and with a 20 mm drop in the set diagnose named a +8 mm offset in
# 10 of 10 labs and a speed-dependent restitution in 8 of 10, where 50-700 mm could not tell them apart
# (BENCHMARKS.md).
CONDITION_SPANS = {"drop": {"drop_height_mm": (20.0, 1000.0)}, "bed_drop": {"drop_height_mm": (50.0, 1000.0)},
                   "roll": {"release_mm": (20.0, 200.0), "incline_deg": (15.0, 45.0)},
                   "slide": {"tilt_rate_deg_s": (0.5, 5.0)}, "bed_slide": {"tilt_rate_deg_s": (0.5, 5.0)}}
REPEATS = 2          # seeds per candidate condition and model
SHOW = 3             # conditions recommended


def recommend_conditions(measurements: MeasurementSet, ranked: dict, runner: Runner, *,
                         setup_overrides: dict | None = None) -> list[dict]:
    """The ``SHOW`` conditions where the two leading candidates of ``ranked`` (``rank_candidates``'s result with
    ``ambiguous_between``) differ most, with both predictions and their relative difference."""
    a, b = ranked["ambiguous_between"][:2]
    pa = ContactParams.from_dict(next(r for r in ranked["ranking"] if r["effect"] == a)["params"])
    pb = ContactParams.from_dict(next(r for r in ranked["ranking"] if r["effect"] == b)["params"])
    candidates = [Condition(rig, ((var, v),))
                  for rig in sorted({c.rig for c in measurements.conditions()})
                  for var, (lo, hi) in CONDITION_SPANS.get(rig, {}).items() for v in (lo, hi)]
    quiet = runner.quiet()
    ra = simulate_conditions(candidates, pa, quiet, repeats=REPEATS, setup_overrides=setup_overrides)
    rb = simulate_conditions(candidates, pb, quiet, repeats=REPEATS, setup_overrides=setup_overrides)
    out = []
    for c in candidates:
        obs = MEASURED_OBSERVABLES[c.rig][0]
        va = [o.values[obs] for o in ra[c] if o.ok]
        vb = [o.values[obs] for o in rb[c] if o.ok]
        if va and vb:
            ma, mb = float(np.mean(va)), float(np.mean(vb))
            out.append({"condition": c.label(), "observable": obs, a: ma, b: mb,
                        "relative_difference": abs(ma - mb) / max(abs(ma), abs(mb), 1e-12)})
    out.sort(key=lambda r: -r["relative_difference"])
    return out[:SHOW]
