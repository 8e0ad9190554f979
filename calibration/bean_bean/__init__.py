"""The bean-bean problem's definition (problem.py: factors, primary observable) and the scale its methods run at
(presets.py), shared by the paper's method (calibration.paper) and history matching (calibration.waves)."""
from calibration.bean_bean.presets import NOT_A_CALIBRATION, PRESETS, SMOKE_REPOSE, not_a_calibration_note
from calibration.bean_bean.problem import FACTOR_NAMES, FACTORS, OBSERVABLE

__all__ = ["FACTORS", "FACTOR_NAMES", "OBSERVABLE", "PRESETS", "SMOKE_REPOSE", "NOT_A_CALIBRATION",
           "not_a_calibration_note"]
