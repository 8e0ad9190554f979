"""Response-surface statistics: designs, quadratic fits, ANOVA, optimisation. Knows nothing of PyBullet.

Not built yet: issue 5 fills this package.
"""
