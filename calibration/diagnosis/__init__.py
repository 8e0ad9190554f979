"""Find where the model fails and which physical effect it lacks.

measurements : bench measurements as a tidy CSV, validated whole (MeasurementSet, Condition)
simulate     : every measured condition simulated through the Runner
residuals    : the statistics of model against measurements (per condition, rig, overall; trends; in words)
compare      : the compare workflow, with an effect added and the error before and after (ModelCheck)
emulate      : per-condition emulators and recalibration of the base model and of each effect
diagnose     : ranking of candidate effects by held-out error, and the verdict (DiagnosisReport)
recommend    : where to measure next when two effects fit about equally
fakelab      : the virtual lab, synthetic measurements with a hidden effect
params       : parameter files and effect specifications
"""
from calibration.data.measurements import (
                                                Condition,
                                                MeasurementSet,
                                                load_conditions,
                                                load_measurements,
                                                paper_measurements,
                                                write_measurements,
)
from calibration.data.params import load_params, parse_effect, with_effect
from calibration.diagnosis.compare import ModelCheck, compare
from calibration.diagnosis.diagnose import DiagnosisReport, diagnose
from calibration.diagnosis.fakelab import DEFAULT_NOISE, fake_lab, parse_noise

__all__ = ["ModelCheck", "compare", "DiagnosisReport", "diagnose", "DEFAULT_NOISE", "fake_lab", "parse_noise",
           "Condition", "MeasurementSet", "load_conditions", "load_measurements", "paper_measurements",
           "write_measurements", "load_params", "parse_effect", "with_effect"]
