"""Response-surface statistics: designs, quadratic fits, ANOVA, optimisation, plots. Knows nothing of PyBullet.

designs  : steepest-ascent paths, central composite and Box-Behnken designs (pyDOE3), coded <-> natural units
model    : QuadraticRSM, a scikit-learn estimator with named terms and coded coefficients
anova    : Design-Expert-style ANOVA (partial SS, lack of fit, pure error, R2 adj/pred, adequate precision) and
           the repeats per design point a non-significant model would need
optimize : optimum inside bounds and the set of factor combinations reaching a target
plots    : surface / contour plots per factor pair, predicted vs actual, residuals (matplotlib, imported lazily)
"""
from rsm.anova import AnovaTable, anova, repeats_for_significance
from rsm.designs import box_behnken, central_composite, rotatable_alpha, steepest_ascent_path, to_coded, to_natural
from rsm.model import QuadraticRSM
from rsm.optimize import optimize_surface, target_set

__all__ = ["AnovaTable", "anova", "repeats_for_significance", "box_behnken", "central_composite", "rotatable_alpha", "steepest_ascent_path",
           "to_coded", "to_natural", "QuadraticRSM", "optimize_surface", "target_set"]
