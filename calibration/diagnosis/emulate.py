"""Each model's emulators, made once: the stage between the plan and the fits. Functions, not a hub: a caller
screens the candidates (``screen_candidates``), builds the models' emulators (``build_models``) and hands each
stage what it needs (fit.score, ranking, recommend and detection limits take a plan and emulators).

On a rig a candidate was screened out of, the base model's emulators serve (its strength does not enter them) and
cost no runs; a reading effect's are the base model's read along its line, also at no run (emulators.py).
"""
from __future__ import annotations

from dataclasses import dataclass

from beans.effects import REGISTRY
from calibration.diagnosis import emulators as emulation
from calibration.diagnosis.plan import ModelSpec, Plan
from calibration.diagnosis.screen import RigScreen, screen_model
from calibration.run.runner import Runner

BASE_MODEL_SPEC = ModelSpec(None, {})


@dataclass(frozen=True)
class ModelEmulators:
    """One model's emulators over every measured rig, and what they cost, rig by rig (0 where they are the base
    model's)."""

    model: ModelSpec
    emulators: dict          # (condition, observable) -> emulator
    repeats: dict            # rig -> the most seeds a design point got (condition by condition)
    design_points: dict      # rig -> points of its grid (more when refined)
    runs: dict               # rig -> run specs its emulators asked for (cached or simulated)


def screen_candidates(plan: Plan, runner: Runner, candidates: list[str]) -> dict[str, dict[str, RigScreen]]:
    """{candidate: {rig: whether its effect at its strongest moves that rig's conditions at all}} (screen.py)."""
    return {name: screen_model(plan, runner, ModelSpec.candidate(name)) for name in candidates}


def acts(screen: dict[str, RigScreen] | None) -> bool:
    """Whether a model can move any measured condition (the base model, with no screen, always can)."""
    return screen is None or any(s.acts for s in screen.values())


def acting_rigs(screens: dict) -> dict[str, set]:
    """{candidate: the rigs its screen says it acts on}."""
    return {name: {rig for rig, r in screen.items() if r.acts} for name, screen in screens.items()}


def _is_reading(model: ModelSpec) -> bool:
    """Whether the model's effect is a measurement model (a reading of the runs, no physics of its own)."""
    return model.effect is not None and REGISTRY.get(model.effect).kind == "measurement"


def _borrows_base(plan: Plan, model: ModelSpec, screen) -> bool:
    """Whether the model takes the base model's emulators on some rig (screened out there, or a reading)."""
    if model.effect is None:
        return False
    return _is_reading(model) or any(not screen[rig].acts for rig in plan.rigs)


def build_emulators(plan: Plan, runner: Runner, model: ModelSpec, *, screen: dict | None = None,
                    base: ModelEmulators | None = None) -> ModelEmulators:
    """The model's emulators (and their runs). ``screen``: the candidate's (screen_model); ``base``: the base
    model's, which serve where the effect is screened out or is a reading."""
    built, repeats, points, runs = {}, {}, {}, {}
    reading = _is_reading(model)
    for rig in plan.rigs:
        screened_out = model.effect is not None and not screen[rig].acts
        if screened_out or reading:
            own = {k: base.emulators[k] for k in plan.rig_keys(rig)}
            built.update(own if screened_out else emulation.read_emulators(model, own))
            repeats[rig] = points[rig] = runs[rig] = 0
            continue
        made = emulation.rig_emulators(plan, runner, model, rig)
        built.update(made.emulators)
        repeats[rig], points[rig], runs[rig] = made.repeats, made.design_points, made.runs
    return ModelEmulators(model, built, repeats, points, runs)


def build_models(plan: Plan, runner: Runner, models: list[ModelSpec],
                 screens: dict | None = None) -> dict[str | None, ModelEmulators]:
    """{effect (None: the base model): its emulators} for ``models``, in their order; the base model's are built
    first when a model borrows them (and kept whether asked for or not, once made). ``screens``: the candidates'
    (screened here when not given)."""
    screens = dict(screens or {})
    for m in models:
        if m.effect is not None and m.effect not in screens:
            screens[m.effect] = screen_model(plan, runner, m)
    out: dict = {}
    for m in models:
        if m.effect is None or _borrows_base(plan, m, screens[m.effect]):
            if None not in out:
                out[None] = build_emulators(plan, runner, BASE_MODEL_SPEC)
        if m.effect is not None:
            out[m.effect] = build_emulators(plan, runner, m, screen=screens[m.effect], base=out.get(None))
    return out
