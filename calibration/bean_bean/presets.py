"""The scale of the paper's bean-bean method's runs, by preset: the heaps, and the repeats of each stage.

Only ``paper`` is a calibration: the bench's 1000 beans and protocol. ``small-heaps`` (250 beans) stand ~5 deg
flatter than full-scale heaps and cannot reach the bench's 31.28 deg in the paper's box (docs/heap-model.md), so it
is kept for benchmarks of the method's cost, never presented as an answer. ``smoke`` checks that a pipeline runs."""
from __future__ import annotations

PRESETS = {
    "paper": {"repose": {}, "ascent_repeats": 1, "center_points": 9, "verify_repeats": 10},
    # 250 beans in the full 36 mm tube (3.7 bean lengths wide, so no plug), 20 solver iterations (what a heap this
    # shallow needs; a 1000-bean heap needs 50), one run per step and 3 centre points: ~6 min on 2 cores.
    "small-heaps": {"repose": {"n_seeds": 250, "solver_iterations": 20}, "ascent_repeats": 1, "center_points": 3,
                    "verify_repeats": 2},
}
# "smoke": a check of the pipeline's structure in about a minute, never a calibration. 30 beans make a monolayer,
# not a heap (~11 mm, two bean thicknesses, standing ~14 deg): one photo usually finds two flanks to fit where four
# from around it usually do not (seeds 0-5: 3 of 6 runs fail with four views), and one bean thickness is accepted
# as a heap so that most runs give a number. The tests run every pipeline on it; the waves take it too.
SMOKE_REPOSE = {"n_seeds": 30, "fill_s": 0.1, "lift_speed_mm_s": 60.0, "renderer": "silhouette", "image_views": 1,
                "min_heap_height_beans": 1.0}
PRESETS["smoke"] = {"repose": SMOKE_REPOSE, "ascent_repeats": 1, "center_points": 3, "verify_repeats": 2, "steps": 4}
# Presets that are not a calibration: results on them say so (the report's title, the CLI's help).
NOT_A_CALIBRATION = ("small-heaps", "smoke")


def not_a_calibration_note(preset: str, n_seeds: int) -> list[str]:
    """The note every bean-bean result on a reduced preset carries first (empty for ``paper``)."""
    if preset not in NOT_A_CALIBRATION:
        return []
    return [f"the {preset!r} preset ({n_seeds}-bean heaps) is not a calibration: heaps this small stand flatter than "
            "the bench's 1000 beans and cannot be compared with its angle; use --preset paper for an answer"]
