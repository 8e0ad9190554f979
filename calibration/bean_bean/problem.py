"""The bean-bean calibration problem, whichever method solves it: the three unknowns (the paper's factors A, B, C)
and the bench reading that is the primary target (the heap's angle of repose). The paper's method (paper/bean.py)
and history matching (waves/) both import it from here; neither imports the other."""
from __future__ import annotations

FACTORS = ("bean_bean.restitution", "bean_bean.static_friction", "bean_bean.rolling_friction")
FACTOR_NAMES = ("A", "B", "C")   # the paper's coded names (Tables 2-4)
OBSERVABLE = "repose_deg"        # the bench reading every bean-bean method matches first
