"""The scale of the paper's method's runs, by preset: the heaps of the bean-bean calibration, the repeats of each
stage, and the bean-steel steps of `reproduce`. ``smoke`` checks that a pipeline runs; it is never a calibration."""
from __future__ import annotations

# Presets: "paper" is the bench protocol at full scale; "fast" keeps the tube and protocol but pours fewer beans
# and runs fewer repeats (see BENCHMARKS.md for how far its answers move from the full scale).
PRESETS = {
    "paper": {"repose": {}, "ascent_repeats": 1, "center_points": 9, "verify_repeats": 10},
    # 250 beans in the full 36 mm tube (3.7 bean lengths wide, so no plug); one run per step and 3 centre points
    # keep `reproduce --preset fast` under 15 minutes on 2 cores (12.6 min). 300 beans took 16.6 min; 50 solver
    # iterations, which a 1000-bean heap needs, took 17.3 min here, where 20 give the same angle on a heap this
    # shallow (BENCHMARKS.md).
    "fast": {"repose": {"n_seeds": 250, "solver_iterations": 20}, "ascent_repeats": 1, "center_points": 3,
             "verify_repeats": 2},
}
# "smoke": a check of the pipeline's structure in about a minute, never a calibration. 30 beans make a monolayer,
# not a heap (~11 mm, two bean thicknesses, standing ~14 deg): one photo usually finds two flanks to fit where four
# from around it usually do not (seeds 0-5: 3 of 6 runs fail with four views), and one bean thickness is accepted
# as a heap so that most runs give a number. The tests run every pipeline on it; the waves take it too.
SMOKE_REPOSE = {"n_seeds": 30, "fill_s": 0.1, "lift_speed_mm_s": 60.0, "renderer": "silhouette", "image_views": 1,
                "min_heap_height_beans": 1.0}
PRESETS["smoke"] = {"repose": SMOKE_REPOSE, "ascent_repeats": 1, "center_points": 3, "verify_repeats": 2, "steps": 4}

# Steel steps per preset: both run the paper's 7 levels x 10 repeats (about a minute with 2 jobs here), so the
# steel answers of "fast" and "paper" are identical and the presets differ only in the repose heaps.
STEEL_PRESETS = {"paper": {}, "fast": {}}
