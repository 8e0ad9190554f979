"""A virtual lab's joint waves set from cached runs, without the verification heaps: what bench_waves_virtual_lab
reports before ``_verify_point`` runs (the same functions, runs and seeds as calibrate_bean_waves), for a session
that must stop before the verification heaps. Simulates whatever runs the cache lacks.

Usage: python -m bench.waves_joint_set CACHE [--lab-seed 1] [--truth 0.45,0.50,0.10] [--alone]  (JSON to stdout)
"""
import argparse
import json

import numpy as np

from beans import ContactPair, ContactParams
from calibration import Condition, MeasurementSet, Runner, fake_lab
from calibration.data.experiment import Experiment
from calibration.data.params import bean_bean_base, steel_values
from calibration.paper.bean import FACTORS
from calibration.stats.history_matching import history_match, principal_axes
from calibration.waves.calibrate import WAVE_PRESETS, _Batches, ascent_box, matched_tests
from calibration.waves.identifiability import identifiability_text

STEEL = {"bean_steel.restitution": 0.445, "bean_steel.static_friction": 0.452, "bean_steel.rolling_friction": 0.091}
parser = argparse.ArgumentParser()
parser.add_argument("cache")
parser.add_argument("--lab-seed", type=int, default=1)
parser.add_argument("--truth", default="0.45,0.50,0.10")
parser.add_argument("--alone", action="store_true", help="the angle alone instead of the four readings + bed drop")
args = parser.parse_args()
TRUTH = tuple(float(v) for v in args.truth.split(","))
readings = ["repose_deg", "bulk_density_kg_m3", "lift_90_out_mm", "heap_height_mm"]
alone = args.alone
runner = Runner(args.cache, jobs=2, progress=False)
truth = ContactParams(ContactPair(*TRUTH), ContactPair(*STEEL.values()))
HEAP = WAVE_PRESETS["paper"]["repose"]
groups = {}
for cond, reps in ((Condition("repose", tuple(sorted(HEAP.items()))), 10),
                   (Condition("bed_drop", (("bed_size_mm", 60.0),)), 30)):
    m = fake_lab(truth, [cond], runner, repeats=reps, seed=args.lab_seed)
    for (c, obs), v in m.groups.items():
        if c.rig == "repose" and obs not in (["repose_deg"] if alone else readings):
            continue
        if alone and c.rig != "repose":
            continue
        groups[(c, obs)] = v
meas = MeasurementSet(groups, f"virtual lab {args.lab_seed}")
cfg = WAVE_PRESETS["paper"]
tests = matched_tests(Experiment.paper(), cfg["repose"], meas, None, None, 10)
batches = _Batches(tests, bean_bean_base(steel_values(STEEL)), runner, None)
box = ascent_box()
match = history_match(batches.simulate, FACTORS, box, [t.target for t in tests], wave_sizes=cfg["wave_sizes"], seed=0,
                      check_emulators=True)
ranges = match.ranges()
share = {k: (ranges[k][1] - ranges[k][0]) / (box[i, 1] - box[i, 0]) for i, k in enumerate(FACTORS)}
axes = principal_axes(match)
text, free = identifiability_text(axes, ranges, box, used={(t.rig.name, t.observable) for t in tests})
out = {"fraction": match.fraction, "ranges": ranges, "range_share": share,
       "truth_in_set": bool(match.contains(np.array(TRUTH))[0]), "stop_reason": match.stop_reason,
       "runs": batches.runs, "failures": batches.failures, "waves": [w.to_dict() for w in match.waves],
       "identifiability": text, "axes": axes}
print(json.dumps(out, indent=1, default=float))
