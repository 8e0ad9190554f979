"""Bench tests recreated in headless PyBullet. A rig knows nothing of calibration."""
import importlib
import inspect
import pkgutil

from rigs.contract import Bounds, Observation, Rig, SimulationFailure, check_rig
from rigs.world import World, WorldSettings
from rigs.parts import create_static_part
from rigs.drop import BedDropRig, DropRig
from rigs.slide import SlideRig
from rigs.bed_slide import BedSlideRig
from rigs.roll import RollRig
from rigs.repose import ReposeRig
from rigs.hopper import HopperRig



def _discover_rigs() -> dict[str, type[Rig]]:
    """Every bench test in this package, by name: each class of a module of rigs/ that defines its own ``name``
    (so a new rig is its file, nothing more here). Two rigs of one name are an error, not a silent overwrite."""
    for module in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{module.name}")
    found: dict[str, type[Rig]] = {}
    stack = list(Rig.__subclasses__())
    while stack:
        cls = stack.pop()
        stack.extend(cls.__subclasses__())
        if "name" in vars(cls) and not inspect.isabstract(cls) and cls.__module__.startswith(f"{__name__}."):
            if found.setdefault(cls.name, cls) is not cls:
                raise ValueError(f"two rigs are named {cls.name!r}: {found[cls.name].__qualname__} and {cls.__qualname__}")
    return dict(sorted(found.items()))


RIGS = _discover_rigs()
# Every observable any rig declares log-scaled (``Rig.log_scale_observables``); an observable's name means the same
# quantity in every rig that has it (a bed drop's rebound_mm is a drop's).
LOG_SCALE_OBSERVABLES = frozenset().union(*(cls.log_scale_observables for cls in RIGS.values()))


def log_scale(observable: str) -> bool:
    """Whether ``observable`` is treated on a log scale (relative errors) by every statistic built on runs."""
    return observable in LOG_SCALE_OBSERVABLES


def trimmed(rig: str, observable: str) -> bool:
    """Whether the runs of ``observable`` on rig ``rig`` are summarised by their trimmed mean (``Rig.trimmed_observables``)."""
    cls = RIGS.get(rig)
    return cls is not None and observable in cls.trimmed_observables


__all__ = ["Bounds", "Observation", "Rig", "SimulationFailure", "check_rig", "World", "WorldSettings",
           "create_static_part", "DropRig", "BedDropRig", "SlideRig", "BedSlideRig", "RollRig", "ReposeRig", "HopperRig",
           "RIGS",
           "LOG_SCALE_OBSERVABLES", "log_scale", "trimmed"]
