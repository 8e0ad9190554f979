"""A diagnosis in progress: the plan (``.plan``, read directly), and each model's screens and emulators, built
(and their runs made) once and remembered, with the fits over them; diagnose, recommend and compare share it.

The stages live in their own modules: plan.py (what will be fitted and run), emulators.py (the runs and the
emulators of each condition's mean), fit.py (chi-square fits, held-out scores, detectable strengths); this class
only remembers what has been built so that no run or emulator is made twice.
"""
from __future__ import annotations

import numpy as np

from beans import ContactParams
from beans.effects import REGISTRY
from calibration.data.measurements import MeasurementSet
from calibration.diagnosis import emulators as emulation
from calibration.diagnosis import fit as fitting
from calibration.diagnosis.plan import MAX_REPEATS, ModelSpec, make_plan  # noqa: F401  (re-exported)
from calibration.diagnosis.results import Score
from calibration.diagnosis.screen import RigScreen, screen_model
from calibration.run.runner import Runner


class Diagnosis:
    """The plan of a diagnosis and every model's emulators and fits, each made once."""

    def __init__(self, measurements: MeasurementSet, base: ContactParams, runner: Runner, *, repeats=2, per_axis=5,
                 seed=0, setup_overrides=None, max_repeats: int | None = None):
        self.plan = make_plan(measurements, base, repeats=repeats, per_axis=per_axis, seed=seed,
                              setup_overrides=setup_overrides, max_repeats=max_repeats)
        self.runner = runner
        self.repeats_used: dict = {}   # (effect, rig) -> the most seeds a design point got (condition by condition)
        self.design_points: dict = {}  # (effect, rig) -> points of its emulators' grid (more when refined)
        self.emulator_runs: dict = {}  # (effect, rig) -> run specs its emulators asked for (cached or simulated)
        self._emulator_memo: dict = {}
        self._screen_memo: dict = {}

    def acting(self, candidates: list[str]) -> dict:
        """{candidate: the rigs its screen says it acts on} (the screens are run here if not yet)."""
        return {name: {rig for rig, r in self.screen(ModelSpec.candidate(name)).items() if r.acts}
                for name in candidates}

    def planned_runs(self, candidates: list[str]) -> tuple[int, int]:
        """The emulator runs of the base model and ``candidates`` on the rigs each acts on (Plan.planned_runs)."""
        return self.plan.planned_runs(candidates, self.acting(candidates))

    def planned_seconds(self, candidates: list[str], workers: int | None = None) -> tuple[float, float]:
        return emulation.planned_seconds(self.plan, self.runner, candidates, workers, self.acting(candidates))

    def points_limited(self, keys, design, runs, emulators) -> bool:
        return emulation.points_limited(self.plan, keys, design, runs, emulators)

    def screen(self, model: ModelSpec) -> dict[str, RigScreen]:
        """{rig: whether the effect at its strongest moves that rig's conditions at all} (screen.py), made once."""
        key = _model_key(model)
        if key not in self._screen_memo:
            self._screen_memo[key] = screen_model(self.plan, self.runner, model)
        return self._screen_memo[key]

    def acts(self, model: ModelSpec) -> bool:
        """Whether the effect can move any measured condition (the base model always can)."""
        return model.effect is None or any(s.acts for s in self.screen(model).values())

    def emulators(self, model: ModelSpec) -> dict:
        """The model's emulators, built (and their runs made) on first use. On a rig the effect was screened out
        of, the base model's serve (its strength does not enter them) and cost no runs; a reading effect's are the
        base model's read along its line, also at no run."""
        key = _model_key(model)
        if key not in self._emulator_memo:
            built = {}
            for rig in self.plan.rigs:
                screened_out = model.effect is not None and not self.screen(model)[rig].acts
                reading = model.effect is not None and REGISTRY.get(model.effect).kind == "measurement"
                if screened_out or reading:
                    # No runs of its own: the base model's emulators serve, as they are where the effect cannot
                    # act, and read along the effect's line where it is a reading (emulators.read_emulators).
                    base = self.emulators(ModelSpec(None, {}))
                    own = {k: base[k] for k in self.plan.rig_keys(rig)}
                    built.update(own if screened_out else emulation.read_emulators(model, own))
                    self.repeats_used[(model.effect, rig)] = 0
                    self.design_points[(model.effect, rig)] = 0
                    self.emulator_runs[(model.effect, rig)] = 0
                    continue
                made = emulation.rig_emulators(self.plan, self.runner, model, rig)
                built.update(made.emulators)
                self.repeats_used[(model.effect, rig)] = made.repeats
                self.design_points[(model.effect, rig)] = made.design_points
                self.emulator_runs[(model.effect, rig)] = made.runs
            self._emulator_memo[key] = built
        return self._emulator_memo[key]

    def best_fit(self, model: ModelSpec, keys=None, values: dict | None = None) -> tuple[dict, float]:
        """The model's best parameters and chi-square over ``keys`` (default: every measured condition), with the
        measured (mean, se) of some keys given by ``values`` instead (on the emulators' scale: the log of the mean
        and the relative se for heights and distances). What a model would make of a measurement not yet taken
        (recommend.py)."""
        use = set(keys) if keys is not None else {k for k, _ in self.plan.groups}
        return fitting.fit(self.plan, model, self.emulators(model), use, {**self.plan.measured, **(values or {})})

    def emulated_mean(self, model: ModelSpec, theta: dict, key) -> tuple[float, float]:
        """The emulated mean of condition ``key`` at parameters ``theta`` and its variance, on the emulators' scale."""
        emu = self.emulators(model)[key]
        return emu.predict(np.array([theta[n] for n in emu.names]))

    def detectable_strength(self, model: ModelSpec, base_theta: dict, replicate_factors=(1, 2, 4),
                            alpha: float = 0.01) -> dict:
        """``fit.detectable_strength`` with this diagnosis's emulators."""
        return fitting.detectable_strength(self.plan, model, self.emulators(ModelSpec(None, {})),
                                           self.emulators(model), base_theta, replicate_factors, alpha)

    def score(self, model: ModelSpec) -> Score:
        """``fit.score`` with this diagnosis's emulators of ``model``."""
        return fitting.score(self.plan, model, self.emulators(model))


def _model_key(model: ModelSpec) -> tuple:
    """What tells two models apart for the memos: the effect and its fixed values."""
    return model.effect, tuple(sorted(model.effect_values.items()))
