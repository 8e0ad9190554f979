"""Compare the model with measurements, and with an effect added: where it fails, and whether the effect helps.

``compare`` simulates every measured condition at the given parameters and reports the statistics of
diagnosis/residuals.py. With ``effect``, the model is simulated again with that effect: at the strength given,
or, when none is given, at the strength recalibrated on these measurements (with the base parameters the data
inform, through diagnosis/emulate.py); the report then has the error per rig before and after.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from beans import ContactParams
from beans.effects import REGISTRY
from calibration.data.measurements import MeasurementSet
from calibration.data.params import with_effect
from calibration.diagnosis.residuals import Comparison, compare_runs
from calibration.diagnosis.simulate import simulate_conditions
from calibration.errors import InputError
from calibration.run.runner import Runner
from rigs.contract import package_version

# Emulator design used to recalibrate an effect whose strength is not given (diagnose's defaults).
RECALIBRATION_REPEATS, RECALIBRATION_GRID = 2, 4


@dataclass(frozen=True)
class ModelCheck:
    """The model against the measurements; with an effect, the same again and the error before and after."""

    measurements: str
    params: dict
    repeats: int
    base: Comparison
    effect: str | None = None
    how: str | None = None            # "as given" or "recalibrated on these measurements"
    effect_params: dict | None = None
    with_effect: Comparison | None = None
    version: str = field(default_factory=package_version)

    def comparisons(self) -> dict[str, Comparison]:
        """{"base": ..., "with NAME": ...} as the figures label them."""
        out = {"base": self.base}
        if self.with_effect is not None:
            out[f"with {self.effect}"] = self.with_effect
        return out

    def error_before_after(self) -> dict | None:
        """RMS relative error and implausible conditions per rig and observable, without and with the effect."""
        if self.with_effect is None:
            return None
        before, after = self.base.summary, self.with_effect.summary
        rows = [{"rig": b["rig"], "observable": b["observable"], "rms_relative_error_before": b["rms_relative_error"],
                 "rms_relative_error_after": a["rms_relative_error"], "implausible_before": b["implausible"],
                 "implausible_after": a["implausible"]} for b, a in zip(before["per_rig"], after["per_rig"])]
        return {"per_rig": rows, "overall_before": before["rms_relative_error"],
                "overall_after": after["rms_relative_error"]}

    def notes(self) -> list[str]:
        """Why some numbers are missing (null in JSON): single replicates, failed runs."""
        out = []
        if any(r["measured_n"] < 2 for r in self.base.records):
            out.append("a condition with one measured replicate has no measured CI or standard error (null): its "
                       "implausibility counts the simulation's scatter only, a lower bound on the misfit")
        for label, comp in self.comparisons().items():
            failed = [r for r in comp.records if r["simulated_n"] == 0]
            if failed:
                reasons = sorted({x for r in failed for x in r["failure_reasons"]})
                out.append(f"{label}: every run failed at {len(failed)} of {len(comp.records)} conditions, so their "
                           f"simulated values are missing (null); reasons: {'; '.join(reasons)[:300]}")
        return out

    def save(self, folder) -> dict:
        """compare.json, compare.md and the figures (per rig; before and after an effect) in ``folder``; returns
        what the JSON holds."""
        from beans.atomic import write_atomically
        from calibration.data.jsonio import write_json
        from calibration.diagnosis.figures import before_after_figure, comparison_figures
        from calibration.diagnosis.render import compare_markdown
        folder = Path(folder)
        out = self.to_dict()
        figs = comparison_figures(self.comparisons(), folder)
        if self.with_effect is not None:
            figs.append(before_after_figure(out["error_before_after"], folder / "error-before-after.png"))
        out["figures"] = [str(f) for f in figs]
        write_json(folder / "compare.json", out)
        write_atomically(folder / "compare.md", compare_markdown(out))
        return out

    def to_dict(self) -> dict:
        out = {"measurements": self.measurements, "params": self.params, "repeats": self.repeats,
               "version": self.version, **self.base.to_dict(), "notes": self.notes()}
        if self.with_effect is not None:
            out["with_effect"] = {"effect": self.effect, "how": self.how, "params": self.effect_params,
                                  **self.with_effect.to_dict()}
            out["error_before_after"] = self.error_before_after()
        return out


def compare(measurements: MeasurementSet, params: ContactParams, runner: Runner, *, repeats: int = 10,
            effect: tuple[str, dict] | None = None, setup_overrides: dict | None = None) -> ModelCheck:
    """Simulate every measured condition with ``repeats`` seeds and compare.

    effect : (name, values) as ``parse_effect`` gives it; without the strength in ``values`` it is recalibrated.
    setup_overrides : setup keys for every rig that has them (e.g. {"bean.n_spheres": 1}).
    """
    if repeats < 2:
        raise InputError(f"repeats = {repeats}: must be >= 2 (a confidence interval needs two)")

    def check(p: ContactParams) -> Comparison:
        return compare_runs(measurements, simulate_conditions(measurements.conditions(), p, runner, repeats=repeats,
                                                              setup_overrides=setup_overrides))

    base = check(params)
    if effect is None:
        return ModelCheck(measurements.source, params.as_dict(), repeats, base)
    name, values = effect
    effect_params, how = recalibrated_effect(measurements, params, runner, name, values, setup_overrides)
    return ModelCheck(measurements.source, params.as_dict(), repeats, base, effect=name, how=how,
                      effect_params=effect_params.as_dict(), with_effect=check(effect_params))


def recalibrated_effect(measurements: MeasurementSet, params: ContactParams, runner: Runner, name: str, values: dict,
                        setup_overrides: dict | None = None) -> tuple[ContactParams, str]:
    """The parameters with effect ``name``: its values as given when they include its strength, else the strength
    (and the base parameters the data inform) recalibrated on ``measurements``."""
    from calibration.diagnosis.emulate import build_models
    from calibration.diagnosis.fit import score
    from calibration.diagnosis.plan import ModelSpec, make_plan
    cls = REGISTRY.get(name)
    if cls.strength in values:
        return with_effect(params, name, values), "as given"
    plan = make_plan(measurements, params, repeats=RECALIBRATION_REPEATS, per_axis=RECALIBRATION_GRID,
                     setup_overrides=setup_overrides)
    model = ModelSpec.candidate(name, values)
    built = build_models(plan, runner, [model])
    return ContactParams.from_dict(score(plan, model, built[name].emulators).params), "recalibrated on these measurements"
