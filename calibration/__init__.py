"""The calibration workflow: the paper's method and the model-checking tools, as functions. One import gives
everything a notebook needs::

    from calibration import Experiment, Runner, calibrate_steel, paper_params
    runner = Runner(".beancal-cache", jobs=2)
    steel = calibrate_steel(Experiment.paper(), runner)
    steel.params                     # {"bean_steel.restitution": ..., ...}
    steel.save("beancal-steel")      # the JSON and figures `beancal calibrate steel` writes

Parameters are ``ContactParams`` (``paper_params()`` is the paper's; ``params.with_values({dotted key: value})``
changes any); where a function takes bean-steel values alone it takes their dotted-key mapping (``steel.params``).
Every function that simulates takes a ``Runner`` (where the runs go: cache, worker processes or a Dask cluster)
and returns a typed result with ``to_dict()`` (its JSON form, with the package version) and, where a command
saves it, ``save(folder)``. The library never prints: progress notes go to the ``beancal`` logger.

Stages, each a folder with its own rendering (render.py: text and Markdown; figures.py):

- ``run/``: RunSpec (one run, its content address), RunCache, Runner, sweep and repeat
- ``data/``: the paper's data, experiment files, measurement and condition CSVs, params files, rigs from dotted keys
- ``stats/``: rules.py (every cutoff and how a mean's uncertainty is computed), the mean emulator, history matching
- ``bean_bean/``: the bean-bean problem's definition (factors, primary observable) and presets, shared by:
- ``paper/``: the paper's method: bean-steel (steel.py), bean-bean (bean.py), rsm fit, the paper check
- ``waves/``: the bean-bean calibration by history matching
- ``reproduce/``: the whole paper end to end, above paper/ and waves/
- ``diagnosis/``: compare, diagnose (plan, emulators, fit, ranking), recommend, the virtual lab
- ``clump/``: the bean model report (``beancal bean``)
- ``cli/``: the ``beancal`` command: parse, call one function, print
"""
from beans import ContactPair, ContactParams
from beans.effects import REGISTRY as EFFECTS
from calibration.clump import BeanReport, bean_report
from calibration.data import (
                              Condition,
                              Experiment,
                              MeasurementSet,
                              build,
                              build_rig,
                              effect_values,
                              load_conditions,
                              load_measurements,
                              load_params,
                              load_steel,
                              paper_bean_spec,
                              paper_data,
                              paper_measurements,
                              paper_params,
                              parse_effect,
                              with_effect,
                              write_measurements,
)
from calibration.diagnosis import DEFAULT_NOISE, DiagnosisReport, ModelCheck, compare, diagnose, fake_lab, parse_noise
from calibration.errors import CalibrationFailure, InputError
from calibration.paper import (
                              BeanCalibration,
                              RsmFit,
                              SteelCalibration,
                              SteelStep,
                              calibrate_bean,
                              calibrate_steel,
                              paper_checks,
                              rsm_fit,
)
from calibration.reproduce import Reproduction, reproduce
from calibration.run import Repeats, RunCache, Runner, Runs, RunSpec, Sweep, grid_specs, repeat, sweep
from calibration.stats import IMPLAUSIBILITY_CUTOFF, SampleSummary, summarize
from calibration.waves import WavesCalibration, calibrate_bean_waves
from rigs.image import measure_repose_angle, read_image

__all__ = [
    "ContactPair", "ContactParams", "EFFECTS", "BeanReport", "bean_report",
    "Condition", "Experiment", "MeasurementSet", "build", "build_rig", "effect_values", "load_conditions",
    "load_measurements", "load_params", "load_steel", "paper_bean_spec", "paper_data", "paper_measurements",
    "paper_params", "parse_effect", "with_effect", "write_measurements",
    "DEFAULT_NOISE", "DiagnosisReport", "ModelCheck", "compare", "diagnose", "fake_lab", "parse_noise",
    "CalibrationFailure", "InputError",
    "BeanCalibration", "Reproduction", "RsmFit", "SteelCalibration", "SteelStep", "calibrate_bean",
    "calibrate_steel", "paper_checks", "reproduce", "rsm_fit",
    "Repeats", "RunCache", "Runner", "Runs", "RunSpec", "Sweep", "grid_specs", "repeat", "sweep",
    "IMPLAUSIBILITY_CUTOFF", "SampleSummary", "summarize",
    "WavesCalibration", "calibrate_bean_waves",
    "measure_repose_angle", "read_image",
]
