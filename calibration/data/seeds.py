"""Every seed a calibration, a check or a virtual lab runs with, from one layout: named streams, each a block of
seeds, and the function that gives a run its seed in it. A run's seed fixes its random draws (the bean's release
orientation, a heap's pour), so two runs that share one share their luck; streams whose runs could be pooled or
compared are disjoint, for every size the limits allow (calibration/data/limits.py; tests/test_seeds.py checks
each stream's function against its block at the limits and the blocks against each other).

Which streams must be disjoint: those of one *family* of rigs. A seed fixes a run only together with its rig, setup
and parameters, so a bean-steel drop and a heap with the same seed have nothing in common. Families: ``steel``
(drop, slide, roll in the bean-steel calibration), ``bean_bean`` (the heaps and bed tests of the paper's bean-bean
method, the check and the waves), ``any`` (the virtual lab and the model runs of compare and diagnose, on any rig).
A stream of family ``any`` meets every stream.

Overlaps known and left (``KNOWN_OVERLAPS``): the model's seeds 0, 1, ... are every simulation's first seeds, and
the calibrations' blocks that start low (the ascent, the CCD, steel stream 0) run the same rigs at other
parameters, never pooled with a compare's or a diagnosis's runs. And the virtual lab's block (100 000 + 1000 x lab seed ...) lies inside the bean-steel
calibration's stream 0 (0 - 9 999 999). A lab's drops and a steel calibration's drops share a seed only at the
same height and parameters, which a calibration's sweep levels meet by chance; moving either block would change
every published number of the README and the docs, for a coincidence no command makes.
"""
from __future__ import annotations

from dataclasses import dataclass

from calibration.data.limits import (
    MAX_CHECK_HEAPS,
    MAX_LAB_RUNS,
    MAX_LAB_SEED,
    MAX_POINTS_PER_WAVE,
    MAX_REPEATS,
    MAX_RUNS_PER_POINT,
    MAX_SEED_STREAM,
    MAX_VERIFICATION_RUNS,
    MAX_WAVES,
)


@dataclass(frozen=True)
class SeedStream:
    name: str
    family: str       # "steel", "bean_bean" or "any" (module docstring)
    start: int
    stop: int         # exclusive, at the limits
    layout: str       # how a seed in it is formed

    def __contains__(self, seed: int) -> bool:
        return self.start <= seed < self.stop


def _within(name: str, **ranges) -> None:
    """ValueError when an index is outside its range: a caller outside the layout is a programmer's error."""
    for key, (value, limit) in ranges.items():
        if not 0 <= value < limit:
            raise ValueError(f"{name}: {key} = {value} outside the seed layout (0-{limit - 1})")


# -- the paper's bean-bean method (calibration/paper/bean.py) and its check (bean_check.py) -------------------
ASCENT_BLOCK = 100   # ascent repeats at every step (the same seeds at every step: the paper's Table 2 rows differ
                     # by their parameters only)
CCD_RETRIES = 2      # a failed CCD run is rerun with a fresh seed, twice at most


def ascent_seed(repeat: int) -> int:
    _within("ascent_seed", repeat=(repeat, ASCENT_BLOCK))
    return repeat


def ccd_seed(run: int, attempt: int = 0) -> int:
    """CCD run ``run``'s seed on its ``attempt``-th try (0 first): 100 + 100 attempt + run."""
    _within("ccd_seed", run=(run, 100), attempt=(attempt, CCD_RETRIES + 1))
    return 100 + 100 * attempt + run


def bean_verification_seed(repeat: int) -> int:
    _within("bean_verification_seed", repeat=(repeat, MAX_VERIFICATION_RUNS))
    return 1000 + repeat


def check_seed(heap: int) -> int:
    """The bean-bean check's heap ``heap`` (reproduce's default bean-bean half): 4000 + heap. It was 7000 + heap
    until 2026-12-24, where the waves' third wave (7000-7999) drew the same pours."""
    _within("check_seed", heap=(heap, MAX_CHECK_HEAPS))
    return 4000 + heap


# -- history matching in waves (calibration/waves) -----------------------------------------------------------
WAVE_BLOCK_REPLICATES = 10   # replicates of a waves point in the waves' first block (5000-8999)


def wave_seed(wave: int, replicate: int, point: int) -> int:
    """Wave ``wave`` (0-based), design point ``point``, replicate ``replicate`` of a target: 5000 + 1000 wave +
    100 replicate + point for the first 10 replicates; replicates 10 and on (a sled scatters enough to need 30 a
    point, 2026-12-24) in the extension block, 40 000 + 3000 wave + 100 (replicate - 10) + point. The first 10
    keep the seeds they always had, so runs made before the extension are still the runs the waves ask for."""
    _within("wave_seed", wave=(wave, MAX_WAVES), replicate=(replicate, MAX_RUNS_PER_POINT),
            point=(point, MAX_POINTS_PER_WAVE))
    if replicate < WAVE_BLOCK_REPLICATES:
        return 5000 + 1000 * wave + 100 * replicate + point
    return 40_000 + _WAVE_EXTENSION_STRIDE * wave + 100 * (replicate - WAVE_BLOCK_REPLICATES) + point


_WAVE_EXTENSION_STRIDE = 100 * (MAX_RUNS_PER_POINT - WAVE_BLOCK_REPLICATES)   # 3000: one wave's extra replicates


def waves_verification_seed(run: int) -> int:
    """The waves' verification run ``run`` (of a heap: its repeat; of a bed test: repeat x its runs a point)."""
    _within("waves_verification_seed", run=(run, MAX_VERIFICATION_RUNS * MAX_RUNS_PER_POINT))
    return 9000 + run


# -- the bean-steel calibration (calibration/paper/steel*.py) -------------------------------------------------
STEEL_VERIFY_ROUND = 9   # round 9 of a pass holds its verifications and the final-set checks that pair with them
_STEEL_STRIDES = (10_000_000, 1_000_000, 100_000, 1_000)   # stream, pass, round, level; a repeat < 1000


def steel_seed(stream: int, pass_index: int, round_index: int, level: int, repeat: int) -> int:
    """Stream s, pass p, round r, level i, repeat j of the bean-steel calibration -> one seed, no two uses alike
    within a stream and no two streams alike."""
    if not (0 <= stream <= MAX_SEED_STREAM and 0 <= pass_index < 10 and 0 <= round_index < 10
            and 0 <= level < 100 and 0 <= repeat < 1000):
        raise ValueError(f"steel_seed({stream}, {pass_index}, {round_index}, {level}, {repeat}): outside the seed "
                         f"layout (stream 0-{MAX_SEED_STREAM}, pass and round 0-9, level 0-99, repeat 0-999)")
    s, p, r, lv = _STEEL_STRIDES
    return stream * s + pass_index * p + round_index * r + level * lv + repeat


# -- the virtual lab and the model runs of compare / diagnose (calibration/diagnosis) ---------------------------
def lab_seed(lab: int, run: int) -> int:
    """Run ``run`` of virtual lab ``lab`` (condition i, replicate r: run = i + r x conditions): 100 000 + 1000 lab
    + run, so no two runs of a lab share a seed and no two labs a run's."""
    _within("lab_seed", lab=(lab, MAX_LAB_SEED + 1), run=(run, MAX_LAB_RUNS))
    return 100_000 + 1000 * lab + run


def model_seed(repeat: int) -> int:
    """A model's run ``repeat`` at a condition in compare, diagnose's emulators, screen and recommend: the same
    seeds 0, 1, ... at every condition and design point (common random numbers: differences are sharper)."""
    _within("model_seed", repeat=(repeat, MAX_REPEATS))
    return repeat


STREAMS = (
    SeedStream("ascent", "bean_bean", 0, ASCENT_BLOCK, "repeat"),
    SeedStream("ccd", "bean_bean", 100, 100 + 100 * (CCD_RETRIES + 1), "100 + 100 attempt + run"),
    SeedStream("bean verification", "bean_bean", 1000, 1000 + MAX_VERIFICATION_RUNS, "1000 + repeat"),
    SeedStream("bean-bean check", "bean_bean", 4000, 4000 + MAX_CHECK_HEAPS, "4000 + heap"),
    SeedStream("waves", "bean_bean", 5000, 5000 + 1000 * MAX_WAVES, "5000 + 1000 wave + 100 replicate + point"),
    SeedStream("waves, replicates 10 on", "bean_bean", 40_000, 40_000 + _WAVE_EXTENSION_STRIDE * MAX_WAVES,
               "40 000 + 3000 wave + 100 (replicate - 10) + point"),
    SeedStream("waves verification", "bean_bean", 9000, 9000 + MAX_VERIFICATION_RUNS * MAX_RUNS_PER_POINT,
               "9000 + run"),
    SeedStream("steel", "steel", 0, (MAX_SEED_STREAM + 1) * _STEEL_STRIDES[0],
               "10^7 stream + 10^6 pass + 10^5 round + 1000 level + repeat"),
    SeedStream("virtual lab", "any", 100_000, 100_000 + 1000 * MAX_LAB_SEED + MAX_LAB_RUNS, "100 000 + 1000 lab + run"),
    SeedStream("model", "any", 0, MAX_REPEATS, "repeat"),
)
# Pairs of streams of one family (or of family "any" with any other) that may share seeds, and why that is
# harmless; every other such pair is disjoint (tests/test_seeds.py).
KNOWN_OVERLAPS = {
    frozenset({"virtual lab", "steel"}): "a lab's drops and a steel calibration's share a seed only at the same "
                                         "height and parameters (module docstring)",
    # The model's seeds 0, 1, ... are every simulation's first seeds; the calibrations' blocks that start at 0
    # (the ascent, steel stream 0) run other parameters on other setups of the same rigs and are never pooled with
    # a compare's or a diagnosis's runs.
    frozenset({"model", "ascent"}): "a calibration's ascent steps are never pooled with a model check's runs",
    frozenset({"model", "steel"}): "a calibration's sweep levels are never pooled with a model check's runs",
    frozenset({"model", "ccd"}): "a calibration's CCD runs are never pooled with a model check's runs",
}
