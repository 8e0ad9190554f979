"""The inputs: the paper's embedded data, experiment files, measurement and condition CSVs, params JSON files,
rigs built from dotted keys, and the one CSV and JSON reader/writer everything shares."""
from calibration.data.experiment import Experiment
from calibration.data.measurements import (
                                           Condition,
                                           MeasurementSet,
                                           load_conditions,
                                           load_measurements,
                                           paper_measurements,
                                           write_measurements,
)
from calibration.data.paper import paper_bean_spec, paper_data, paper_params
from calibration.data.params import effect_values, load_params, load_steel, parse_effect, with_effect
from calibration.data.setups import build, build_rig

__all__ = ["Experiment", "Condition", "MeasurementSet", "load_conditions", "load_measurements", "paper_measurements",
           "write_measurements", "paper_bean_spec", "paper_data", "paper_params", "effect_values", "load_params",
           "load_steel", "parse_effect", "with_effect", "build", "build_rig"]
