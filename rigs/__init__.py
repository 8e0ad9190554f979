"""Bench tests recreated in headless PyBullet. A rig knows nothing of calibration."""
from rigs.contract import Bounds, Observation, Rig, SimulationFailure, check_rig
from rigs.world import World, WorldSettings
from rigs.parts import create_static_part
from rigs.drop import BedDropRig, DropRig
from rigs.slide import BedSlideRig, SlideRig
from rigs.roll import RollRig
from rigs.repose import ReposeRig
from rigs.hopper import HopperRig

RIGS = {cls.name: cls for cls in (DropRig, SlideRig, RollRig, ReposeRig, BedDropRig, BedSlideRig, HopperRig)}
# Every observable any rig declares log-scaled (``Rig.log_scale_observables``); an observable's name means the same
# quantity in every rig that has it (a bed drop's rebound_mm is a drop's).
LOG_SCALE_OBSERVABLES = frozenset().union(*(cls.log_scale_observables for cls in RIGS.values()))


def log_scale(observable: str) -> bool:
    """Whether ``observable`` is treated on a log scale (relative errors) by every statistic built on runs."""
    return observable in LOG_SCALE_OBSERVABLES

__all__ = ["Bounds", "Observation", "Rig", "SimulationFailure", "check_rig", "World", "WorldSettings",
           "create_static_part", "DropRig", "BedDropRig", "SlideRig", "BedSlideRig", "RollRig", "ReposeRig", "HopperRig",
           "RIGS",
           "LOG_SCALE_OBSERVABLES", "log_scale"]
