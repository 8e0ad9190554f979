"""The seed layout (calibration/data/seeds.py): every stream's function stays inside its block for every index the
limits allow, streams that meet (one family, or family "any" with any) are disjoint unless the module says why
not, and the commands refuse sizes beyond the limits rather than run into another stream's seeds."""
import itertools

import pytest

from calibration import InputError
from calibration.data import seeds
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

STREAM = {s.name: s for s in seeds.STREAMS}
# Each stream's function at the first and the last index its limits allow.
EXTREMES = {
    "ascent": [seeds.ascent_seed(0), seeds.ascent_seed(seeds.ASCENT_BLOCK - 1)],
    "ccd": [seeds.ccd_seed(0), seeds.ccd_seed(99, seeds.CCD_RETRIES)],
    "bean verification": [seeds.bean_verification_seed(0), seeds.bean_verification_seed(MAX_VERIFICATION_RUNS - 1)],
    "bean-bean check": [seeds.check_seed(0), seeds.check_seed(MAX_CHECK_HEAPS - 1)],
    "waves": [seeds.wave_seed(0, 0, 0),
              seeds.wave_seed(MAX_WAVES - 1, seeds.WAVE_BLOCK_REPLICATES - 1, MAX_POINTS_PER_WAVE - 1)],
    "waves, replicates 10 on": [seeds.wave_seed(0, seeds.WAVE_BLOCK_REPLICATES, 0),
                                seeds.wave_seed(MAX_WAVES - 1, MAX_RUNS_PER_POINT - 1, MAX_POINTS_PER_WAVE - 1)],
    "waves verification": [seeds.waves_verification_seed(0),
                           seeds.waves_verification_seed(MAX_VERIFICATION_RUNS * MAX_RUNS_PER_POINT - 1)],
    "steel": [seeds.steel_seed(0, 0, 0, 0, 0), seeds.steel_seed(MAX_SEED_STREAM, 9, 9, 99, 999)],
    "virtual lab": [seeds.lab_seed(0, 0), seeds.lab_seed(MAX_LAB_SEED, MAX_LAB_RUNS - 1)],
    "model": [seeds.model_seed(0), seeds.model_seed(MAX_REPEATS - 1)],
}


def test_every_stream_is_described_and_its_function_stays_in_its_block():
    assert set(EXTREMES) == set(STREAM)
    for name, (first, last) in EXTREMES.items():
        assert first == STREAM[name].start and last in STREAM[name] and last + 1 == STREAM[name].stop, name


def test_streams_that_meet_never_overlap_but_where_the_module_says_why():
    overlapping = set()
    for a, b in itertools.combinations(seeds.STREAMS, 2):
        if a.family != b.family and "any" not in (a.family, b.family):
            continue   # a seed fixes a run only with its rig: other families' runs have nothing in common
        if a.start < b.stop and b.start < a.stop:
            overlapping.add(frozenset({a.name, b.name}))
    assert overlapping == set(seeds.KNOWN_OVERLAPS), overlapping ^ set(seeds.KNOWN_OVERLAPS)


def test_the_old_check_block_would_have_met_the_third_wave():
    """Until 2026-12-24 the check's heaps took 7000 + heap: the waves' third wave (wave index 2) drew those pours."""
    assert 7000 in range(seeds.wave_seed(2, 0, 0), seeds.wave_seed(2, seeds.WAVE_BLOCK_REPLICATES - 1, MAX_POINTS_PER_WAVE - 1) + 1)
    assert all(seeds.check_seed(h) not in STREAM["waves"] for h in range(MAX_CHECK_HEAPS))


def test_the_first_ten_replicates_keep_the_seeds_runs_were_made_with():
    """Runs cached and packed in the ledger before the extension (2026-12-24) are found again."""
    assert [seeds.wave_seed(1, r, 7) for r in (0, 9)] == [6007, 6907]
    assert seeds.wave_seed(1, 10, 7) == 43_007


def test_within_a_stream_no_two_uses_share_a_seed():
    waves = {seeds.wave_seed(w, r, i) for w in range(MAX_WAVES) for r in range(MAX_RUNS_PER_POINT)
             for i in range(MAX_POINTS_PER_WAVE)}
    assert len(waves) == MAX_WAVES * MAX_RUNS_PER_POINT * MAX_POINTS_PER_WAVE
    ccd = {seeds.ccd_seed(i, a) for i in range(100) for a in range(seeds.CCD_RETRIES + 1)}
    assert len(ccd) == 100 * (seeds.CCD_RETRIES + 1)
    labs = {seeds.lab_seed(lab, run) for lab in (0, 1, MAX_LAB_SEED) for run in (0, MAX_LAB_RUNS - 1)}
    assert len(labs) == 6


@pytest.mark.parametrize("call", [
    lambda: seeds.wave_seed(MAX_WAVES, 0, 0), lambda: seeds.wave_seed(0, MAX_RUNS_PER_POINT, 0),
    lambda: seeds.wave_seed(0, 0, MAX_POINTS_PER_WAVE), lambda: seeds.ccd_seed(0, seeds.CCD_RETRIES + 1),
    lambda: seeds.check_seed(MAX_CHECK_HEAPS), lambda: seeds.lab_seed(MAX_LAB_SEED + 1, 0),
    lambda: seeds.lab_seed(0, MAX_LAB_RUNS), lambda: seeds.model_seed(-1),
    lambda: seeds.steel_seed(MAX_SEED_STREAM + 1, 0, 0, 0, 0),
])
def test_an_index_outside_the_layout_is_an_error(call):
    with pytest.raises(ValueError, match="outside the seed layout"):
        call()


def test_commands_refuse_sizes_beyond_the_layout():
    from calibration import fake_lab
    from calibration.waves.calibrate import _config
    with pytest.raises(InputError, match=f"1-{MAX_WAVES} waves"):
        _config("smoke", {"wave_sizes": (4,) * (MAX_WAVES + 1)})
    with pytest.raises(InputError, match="wave_sizes"):
        _config("smoke", {"wave_sizes": (MAX_POINTS_PER_WAVE,)})
    with pytest.raises(InputError, match=f"virtual lab's seed must be an integer in 0-{MAX_LAB_SEED}"):
        fake_lab(None, [], None, repeats=1, seed=MAX_LAB_SEED + 1)
