"""The calibration workflow: the paper's method and the model-checking tools, as functions.

It composes beans, rigs and rsm; nothing imports it. Every function that simulates takes a ``Runner`` (where
the runs go: cache, worker processes or a Dask cluster) and returns a typed result with ``to_dict()``::

    from calibration import Experiment, Runner, calibrate_steel
    runner = Runner(".beancal-cache", jobs=2)
    steel = calibrate_steel(Experiment.paper(), runner)
    steel.params                     # {"bean_steel.restitution": ..., ...}

Stages: runner (RunSpec, RunCache, Runner), setups (rigs from dotted keys), experiment (bench data),
single_factor (bean-steel), bean_bean (bean-bean), reproduce (both, with the report), diagnosis/ (compare,
diagnose, recommend, the virtual lab), figures and report (every rendering), cli/ (the ``beancal`` command).
"""
from calibration.data.experiment import Experiment
from calibration.data.setups import build, build_rig
from calibration.diagnosis import (
                                   Condition,
                                   DiagnosisReport,
                                   MeasurementSet,
                                   ModelCheck,
                                   compare,
                                   diagnose,
                                   fake_lab,
                                   load_conditions,
                                   load_measurements,
                                   load_params,
                                   parse_effect,
                                   with_effect,
)
from calibration.errors import CalibrationFailure, InputError
from calibration.paper.bean import BeanCalibration, calibrate_bean
from calibration.paper.reproduce import Reproduction, reproduce
from calibration.paper.steel import SteelCalibration, SteelStep, calibrate_steel
from calibration.run.runner import RunCache, Runner, Runs, RunSpec, grid_specs
from calibration.run.sweep import repeat, sweep

__all__ = ["BeanCalibration", "calibrate_bean", "Condition", "DiagnosisReport", "MeasurementSet", "ModelCheck",
           "compare", "diagnose", "fake_lab", "load_conditions", "load_measurements", "load_params", "parse_effect",
           "with_effect", "CalibrationFailure", "InputError", "Experiment", "Reproduction", "reproduce", "RunCache",
           "Runner", "Runs", "RunSpec", "grid_specs", "build", "build_rig", "SteelCalibration", "SteelStep",
           "calibrate_steel", "repeat", "sweep"]
