"""Bench tests recreated in headless PyBullet. A rig knows nothing of calibration."""
from rigs.contract import Observation, Rig, SimulationFailure, check_rig
from rigs.world import World, WorldSettings
from rigs.parts import create_static_part
from rigs.drop import BedDropRig, DropRig
from rigs.slide import BedSlideRig, SlideRig
from rigs.roll import RollRig
from rigs.repose import ReposeRig

RIGS = {cls.name: cls for cls in (DropRig, SlideRig, RollRig, ReposeRig, BedDropRig, BedSlideRig)}

__all__ = ["Observation", "Rig", "SimulationFailure", "check_rig", "World", "WorldSettings",
           "create_static_part", "DropRig", "BedDropRig", "SlideRig", "BedSlideRig", "RollRig", "ReposeRig", "RIGS"]
