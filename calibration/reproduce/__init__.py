"""`beancal reproduce`: the paper's whole method end to end (reproduce.py), above the paper's method
(calibration.paper) and history matching (calibration.waves), which it runs; its report and summary (render.py)."""
from calibration.reproduce.reproduce import Reproduction, reproduce

__all__ = ["Reproduction", "reproduce"]
