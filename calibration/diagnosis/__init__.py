"""Find where the model fails and which physical effect it lacks.

simulate     : every measured condition simulated through the Runner
residuals    : the statistics of model against measurements (per condition, rig, overall; trends; in words)
compare      : the compare workflow, with an effect added and the error before and after (ModelCheck)
diagnose     : the pipeline (DiagnosisReport): plan -> screen -> emulate -> fit -> ranking -> recommend, each
               stage taking what it needs (rank_on: the ranking stage from a plan)
emulate      : each model's emulators built once (screen_candidates, build_models -> ModelEmulators)
results      : the typed results (Score, HeldOut, CandidateRank, BaseFit, Ranking)
plan         : which parameters each rig informs, the emulator grids, what their runs cost
screen       : whether a candidate at its strongest can move a rig's conditions at all, before its emulators
emulators    : the runs and the emulators of each condition's mean
fit          : recalibration by chi-square, held-out scores, detectable strengths
ranking      : the candidates ranked and the verdict
recommend    : where to measure next when two effects fit about equally
fakelab      : the virtual lab, synthetic measurements with a hidden effect
render, figures : text, Markdown and figures of compare and diagnose

Measurements and parameter files are read by calibration/data (measurements.py, params.py).
"""
from calibration.diagnosis.compare import ModelCheck, compare
from calibration.diagnosis.diagnose import DiagnosisReport, diagnose
from calibration.diagnosis.fakelab import DEFAULT_NOISE, fake_lab, parse_noise

__all__ = ["ModelCheck", "compare", "DiagnosisReport", "diagnose", "DEFAULT_NOISE", "fake_lab", "parse_noise"]
