"""Rules a whole bench's data (drops, slides and rolls in one set, issue 29 item 4) needs beyond one rig's."""
import math

import pytest

from calibration.diagnosis.fit import heldout_misfit


def test_one_rigs_noise_does_not_cancel_another_rigs_misfit():
    """The held-out misfit (the held-out error beyond noise) is clipped at 0 rig by rig before it is pooled. The
    numbers are like the README's whole-bench set: four drops 8.7 % off (RMS) whose noise is larger (a mean of ten
    12-sphere drops ~10 % uncertain, and the emulators' error at the held-out fit), six rolls 8 % off and known to
    ~1.5 %. Pooled unclipped the drops' negative excess cancels the rolls' misfit; clipped per rig it stays (and
    one rig alone gives the same number either way)."""
    drops, rolls = [0.09, -0.08, 0.10, -0.08], [0.08, -0.07, 0.09, -0.08, 0.08, -0.09]
    drop_noise, roll_noise = [0.15 ** 2] * 4, [0.015 ** 2] * 6
    errors, noise = drops + rolls, drop_noise + roll_noise
    unclipped = sum(e * e for e in errors) - sum(noise)
    assert unclipped < 0                                                     # what pooling did before
    roll_excess = sum(e * e for e in rolls) - sum(roll_noise)
    assert heldout_misfit(errors, noise, ["drop"] * 4 + ["roll"] * 6) == pytest.approx(math.sqrt(roll_excess / 10))
    assert heldout_misfit(errors, noise) == 0.0                              # no rigs given: one pool
    assert heldout_misfit(rolls, roll_noise, ["roll"] * 6) == pytest.approx(heldout_misfit(rolls, roll_noise))
    assert heldout_misfit(drops, drop_noise, ["drop"] * 4) == 0.0            # noise explains it all
