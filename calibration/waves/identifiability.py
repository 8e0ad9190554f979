"""What the bean-bean set says: which combination the measurements pin and which parameters they leave free,
and the test that would pin each (the sentences of a waves calibration's identifiability)."""
from __future__ import annotations

import numpy as np

from calibration.bench_tests import informative_readings
from calibration.waves.information import measurement_advice

SHORT = {"bean_bean.restitution": "restitution", "bean_bean.static_friction": "static friction",
         "bean_bean.rolling_friction": "rolling friction"}
FREE_SHARE = 0.8  # a parameter whose plausible range spans this much of its box is left free by the angle
ISOTROPIC_SPREAD_RATIO = 0.8  # narrowest / widest spread of the set above which no combination is pinned


def identifiability_text(axes: list[dict], ranges: dict, bounds: np.ndarray,
                         used: set = frozenset()) -> tuple[list[str], list[str]]:
    """(sentences, free parameters): the pinned combination in natural units, and what the measurements leave
    free, with the measurements that would pin it and how many runs they need (calibration.waves.information;
    ``used``: the (rig, observable) pairs already matched)."""
    sentences, free = [], []
    what = "the angle" if len(used) <= 1 else "the measurements"
    if axes and axes[0]["spread"] >= ISOTROPIC_SPREAD_RATIO * axes[-1]["spread"]:
        # As wide across its narrowest axis as along its widest (a box-filling set is 0.29 every way): the
        # narrowest axis is then noise in the sample's principal axes, not a combination that was pinned.
        sentences.append(f"{what} pins no combination of the parameters: the set is about as wide every way "
                         f"({axes[0]['spread']:.2f} of the box across its narrowest axis, {axes[-1]['spread']:.2f} "
                         "along its widest; sd of the plausible points)")
    elif axes:
        narrow = axes[0]
        # Box-scaled weights to natural units: sum v_i (x_i - lo_i) / w_i.
        coef = {k: v / (bounds[i, 1] - bounds[i, 0]) for i, (k, v) in enumerate(narrow["direction"].items())}
        lead = max(coef, key=lambda k: abs(coef[k]))
        terms = [f"{coef[k] / coef[lead]:+.2f} x {SHORT[k]}" for k in coef if k != lead]
        sentences.append(f"{what} {'pins' if len(used) <= 1 else 'pin'} roughly {SHORT[lead]} {' '.join(terms)} (the set is {narrow['spread']:.2f} "
                         f"of the box wide across that direction, against {axes[-1]['spread']:.2f} along its widest)")
    for i, (k, (lo, hi)) in enumerate(ranges.items()):
        share = (hi - lo) / (bounds[i, 1] - bounds[i, 0])
        if share >= FREE_SHARE:
            free.append(k)
            readings = informative_readings()
            here = [m for m, info in readings.items() if k in info.runs_for_a_tenth and m in used]
            if here:
                m = min(here, key=lambda m: readings[m].runs_for_a_tenth[k])
                sentences.append(f"{SHORT[k]} is free over {lo:.3g}-{hi:.3g} ({share:.0%} of its range) even with "
                                 f"{readings[m].described}: more runs of it would narrow it "
                                 f"(~{readings[m].runs_for_a_tenth[k]} pin "
                                 "a tenth of its box)")
            else:
                sentences.append(f"{SHORT[k]} is free over {lo:.3g}-{hi:.3g} ({share:.0%} of its range): measure it "
                                 f"another way, {measurement_advice(k, used)}")
    return sentences, free
