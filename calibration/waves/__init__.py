"""The bean-bean calibration by history matching in waves: the targets matched (targets.py), the waves and the
verified point (calibrate.py), what the set pins and leaves free (identifiability.py); rendered by render.py and
figures.py (the pairs plot)."""
from calibration.waves.calibrate import (
                                         WAVE_PRESETS,
                                         WavesCalibration,
                                         WavesMatch,
                                         ascent_box,
                                         calibrate_bean_waves,
                                         match_bean_waves,
)

__all__ = ["WAVE_PRESETS", "WavesCalibration", "WavesMatch", "ascent_box", "calibrate_bean_waves", "match_bean_waves"]
