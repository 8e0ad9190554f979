"""The paper's method: the bean-steel calibration (steel.py: the passes and the whole set checked; steel_step.py:
one single-factor step; steel_plan.py: the steps an experiment defines; render_steel.py: its text), the bean-bean
steepest ascent, CCD and response surfaces (bean.py), a quadratic surface with ANOVA on any design table
(rsm_fit.py), the paper's own derived numbers rechecked (checks.py), and the paper's bean-bean values checked on full-scale heaps (bean_check.py); rendered
by render.py and figures.py. The whole paper end to end (``reproduce``) is calibration.reproduce, above this
package and calibration.waves."""
from calibration.paper.bean import BeanCalibration, calibrate_bean
from calibration.paper.checks import paper_checks
from calibration.paper.rsm_fit import RsmFit, rsm_fit
from calibration.paper.steel import SteelCalibration, calibrate_steel
from calibration.paper.steel_step import SteelStep

__all__ = ["BeanCalibration", "calibrate_bean", "paper_checks", "RsmFit", "rsm_fit",
           "SteelCalibration", "SteelStep", "calibrate_steel"]
