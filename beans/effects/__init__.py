"""Physics the base contact model lacks, applied inside the PyBullet step.

An effect has named parameters (dotted ``effects.NAME.KEY`` everywhere: CLI, JSON, CSV), physical bounds, an
explanation of the physics and of its signature in the bench tests, and a literature reference. Before every
step the World calls ``before_step`` of each active effect, which may apply forces and torques or modulate a
bean's coefficients from its state. An effect whose strength parameter is 0 is not instantiated at all, so the
run is identical to the base model's.

A user adds an effect by subclassing :class:`Effect` in a Python file of their own and loading it with
``--effect-module FILE.py`` (:func:`load_effect_module`); see ``docs/my_effect.py``.
"""
from beans.effects.base import Effect, EffectParameter
from beans.effects.catalogue import (BUILTIN_EFFECTS, AirDrag, Cohesion, LoadDependentFriction, ReboundReadingOffset,
                                     ReboundReadingScale, VelocityDependentRestitution, ViscousRollingResistance)
from beans.effects.registry import BUILTIN_NAMES, REGISTRY, EffectRegistry, build_effects

__all__ = ["Effect", "EffectParameter", "BUILTIN_EFFECTS", "AirDrag", "Cohesion", "LoadDependentFriction",
           "ReboundReadingOffset", "ReboundReadingScale", "VelocityDependentRestitution", "ViscousRollingResistance", "BUILTIN_NAMES",
           "REGISTRY", "EffectRegistry", "build_effects"]
