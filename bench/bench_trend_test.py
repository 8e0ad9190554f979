"""Power and size of compare's trend test under common random numbers (issue 13), on synthetic records.

compare runs every condition with the same seeds, so one seed's luck (how the clump lands) moves the model's
runs at every condition together. This draws records as compare makes them: a model whose runs share a
log-normal seed factor (sd SEED_SD) at every height plus their own scatter (OWN_SD), and a bench whose mean is
ratio(h) x the model's with independent replicates (MEAS_SD). It counts how often the trend test says p < 0.05
for a fall of measured/model over the heights (0 = no trend: the test's size), with the runs paired by seed (the
test as built) and unpaired (each condition's runs taken as independent, the test before 2026-12-16).

Usage: python -m bench.bench_trend_test [DRAWS]   (one JSON line a setting)
"""
import json
import sys

import numpy as np

from tests.helpers import trend_records, unpaired  # noqa: E402  (the suite's generator: one definition)

from calibration.diagnosis.residuals import _trend  # noqa: E402

HEIGHTS = {5: (120.0, 250.0, 400.0, 550.0, 700.0), 7: (120.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0)}


def records(rng, fall, heights, seed_sd, own_sd, meas_sd):
    """Records whose measured/model ratio falls linearly by ``fall`` over the heights, centred on 1."""
    def ratio(h):
        return 1 + fall / 2 - fall * (h - heights[0]) / (heights[-1] - heights[0])
    return trend_records(rng, ratio, seed_sd, own_sd, meas_sd, heights=heights)


if __name__ == "__main__":
    draws = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    for n_heights in (5, 7):
        for seed_sd, own_sd, meas_sd in ((0.3, 0.05, 0.02), (0.3, 0.05, 0.1), (0.1, 0.1, 0.1)):
            for fall in (0.0, 0.06, 0.12, 0.25):
                rng = np.random.default_rng(7)
                sets = [records(rng, fall, HEIGHTS[n_heights], seed_sd, own_sd, meas_sd) for _ in range(draws)]
                paired = np.mean([_trend(r, "drop_height_mm")["p_value"] < 0.05 for r in sets])
                indep = np.mean([_trend(unpaired(r), "drop_height_mm")["p_value"] < 0.05 for r in sets])
                print(json.dumps({"heights": n_heights, "seed_sd": seed_sd, "own_sd": own_sd, "meas_sd": meas_sd,
                                  "fall": fall, "draws": draws, "p<0.05 paired": round(float(paired), 3),
                                  "p<0.05 unpaired": round(float(indep), 3)}), flush=True)
