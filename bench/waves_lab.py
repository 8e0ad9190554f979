"""The virtual lab of issue 28 item 5, in one place: its bean-steel values, its default truth, the bean-bean tests
it can make (the heap at a waves preset's size, the aimed bed drop, the 12-bean sled) and its measurements.
bench_waves_virtual_lab (the waves and their verification) and waves_joint_set (the waves' set from a cache,
without verification) both make their lab here, so the same lab seed gives the same measurements in both."""

from beans import ContactPair, ContactParams
from calibration import Condition, MeasurementSet, Runner, fake_lab
from calibration.stats.rules import summarize, trimmed_mean_and_se
from calibration.waves.calibrate import WAVE_PRESETS
from rigs import trimmed

TRUTH_BB = (0.45, 0.50, 0.10)
STEEL = {"bean_steel.restitution": 0.445, "bean_steel.static_friction": 0.452, "bean_steel.rolling_friction": 0.091}
JOINT_READINGS = ("repose_deg", "bulk_density_kg_m3", "lift_90_out_mm", "heap_height_mm")
BED_TESTS = {  # rig -> (condition, lab replicates)
    # Bed tests are minutes at a bench and seconds in the model: from 2026-12-24 the labs take 60 drops and 40 rolls
    # and slides, which the waves' projection (bench/waves_projection.py) says the halving needs (at 30/20/20 rolling
    # friction kept 59 % of its box, at these 47 %).
    "bed_drop": (Condition("bed_drop", (("bed_size_mm", 60.0),)), 60),
    # A bean timed over its first 30 mm down a 35 deg bed (the rig's default since 2026-12-25): log time +0.10
    # across rolling friction's box, run sd ~0.013 (bench/bench_bean_bean_tests.py); for a day over 40 mm (+0.13 at
    # 0.020, rough in restitution: lab 3's roll emulator widened 6x), until then over 150 mm (+0.21 at 0.055, and
    # beans with high rolling friction stopped short of the mark: lab 2 lost two design points so).
    "bed_roll": (Condition("bed_roll", ()), 40),
    # The rig's default sled since 2026-12-24 (three beans end to end along the slope on a 60 mm bed, 10 deg/s,
    # confirmed over 5 mm): +14 deg across static friction's box, onset sd 5.5 deg across it (lab 1's waves; 40
    # lab slides left static friction 58 % of its box, so 80 from lab 2 on). Until then this lab's sled was 12
    # beans in a grid (sd 5.4 deg, +10 deg; bench/bench_bean_bean_tests.py).
    "bed_slide": (Condition("bed_slide", ()), 80),
}


def lab_truth(truth_bb=TRUTH_BB) -> ContactParams:
    """The lab's parameters: bean-bean ``truth_bb`` (e, mu_s, mu_r) and the lab's bean-steel values."""
    return ContactParams(ContactPair(*truth_bb), ContactPair(*(STEEL[k] for k in STEEL)))


def heap_condition(preset: str) -> Condition:
    """The heap the lab pours: the waves preset's."""
    return Condition("repose", tuple(sorted(WAVE_PRESETS[preset]["repose"].items())))


def lab_measurements(truth: ContactParams, runner: Runner, *, lab_seed: int, preset: str, tests=(),
                     readings=("repose_deg",), lab_heaps: int = 10, log=None) -> tuple[MeasurementSet, dict]:
    """The lab's measurements (its heaps' ``readings`` and each bed test in ``tests``, each rig its own fake_lab
    call with the lab seed) and a summary {"rig observable": mean, se, n, failed}; ``log`` gets one line a group."""
    groups, lab = {}, {}
    for rig, (cond, reps) in [("repose", (heap_condition(preset), lab_heaps)), *((t, BED_TESTS[t]) for t in tests)]:
        measured = fake_lab(truth, [cond], runner, repeats=reps, seed=lab_seed)
        for (c, obs), values in measured.groups.items():
            if rig == "repose" and obs not in readings:
                continue      # a heap's other readings: matched only when asked for
            groups[(c, obs)] = values
            # What the waves match: the trimmed mean where the rig's runs catch (rigs.trimmed), as targets.py takes it.
            trim = trimmed(rig, obs)
            mean, se = trimmed_mean_and_se(values) if trim else (float(values.mean()), summarize(values).se)
            entry = {"mean": mean, "se": se, "n": len(values), "failed": measured.failed_runs, "trimmed_mean": trim}
            lab[f"{rig} {obs}"] = entry
            if log:
                log(f"lab {rig} {obs}: {entry['mean']:.4g} +- {entry['se']:.2g} (se, n {len(values)}, "
                    f"failed {measured.failed_runs})")
    return MeasurementSet(groups, f"virtual lab {lab_seed}"), lab


def keep_only(meas: MeasurementSet, keep: set) -> MeasurementSet:
    """The groups of ``meas`` whose (rig, observable) is in ``keep``."""
    return MeasurementSet({k: v for k, v in meas.groups.items() if (k[0].rig, k[1]) in keep}, meas.source)


__all__ = ["BED_TESTS", "JOINT_READINGS", "STEEL", "TRUTH_BB", "heap_condition", "keep_only",
           "lab_measurements", "lab_truth"]
