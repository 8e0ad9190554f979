"""The paper's bean-bean answer checked at full scale: a few heaps of the bench's 1000 beans at the paper's
calibrated values (0.39, 0.53, 0.092), their mean with its 95 % CI against the bench's 31.28 deg and the paper's
EDEM 31.79 deg. One heap scatters ~1.7 deg, so a few heaps pin the mean to ~+-1.5 deg: enough to say whether the
paper's values reproduce the bench in this model, not to tell them from the other values in the paper's box that
do too (one test cannot pin three parameters: see the waves)."""
from __future__ import annotations

from dataclasses import dataclass

from calibration.bean_bean.problem import FACTORS, OBSERVABLE
from calibration.data.experiment import Experiment
from calibration.data.paper import paper_data
from calibration.data.params import bean_bean_base, steel_values
from calibration.data.seeds import check_seed
from calibration.data.setups import build_rig
from calibration.errors import CalibrationFailure, InputError
from calibration.run.runner import Runner, RunSpec
from calibration.stats.verification import Verification


@dataclass(frozen=True)
class BeanBeanCheck:
    """The heaps at the paper's bean-bean values and what they say."""

    verification: Verification
    n_seeds: int           # beans a heap
    edem_deg: float        # the paper's own simulated angle at these values

    def sentence(self) -> str:
        v = self.verification
        caveat = ("This says whether the paper's values reproduce the bench in this model, not that they are the "
                  "answer: other values in the paper's box reproduce it too (one test cannot pin three parameters, "
                  "and every heap reading moves static and rolling friction the same way, so heaps pin only a "
                  "combination of them: `calibrate bean --method waves` says which). Three bed tests pin the rest: "
                  "docs/bench-protocols.md, with a CSV template that `--measurements` takes")
        if v.ci95 is None:
            return (f"one heap of {self.n_seeds} beans at the paper's values read {v.mean:.2f} deg (no CI from one "
                    f"heap) against the bench's {v.bench:g} deg. {caveat}")
        lo, hi = v.ci95
        where = "inside" if lo <= v.bench <= hi else "outside"
        return (f"{v.n} heaps of {self.n_seeds} beans at the paper's values read {v.mean:.2f} deg (95 % CI {lo:.2f}-"
                f"{hi:.2f}): the bench's {v.bench:g} deg is {where} it, the paper's EDEM {self.edem_deg:g} deg "
                f"{'inside' if lo <= self.edem_deg <= hi else 'outside'}. {caveat}")

    def to_dict(self) -> dict:
        v = self.verification
        return {"params": dict(v.params), "n_seeds": self.n_seeds, "mean": v.mean, "sd": v.sd, "n": v.n,
                "ci95": None if v.ci95 is None else list(v.ci95), "relative_error": v.relative_error,
                "bench": v.bench, "edem_deg": self.edem_deg, "angles_deg": list(v.values), "seeds": list(v.seeds),
                "sentence": self.sentence()}


def check_bean_bean(experiment: Experiment, steel, runner: Runner, *, heaps: int = 4, repose: dict | None = None,
                    out_dir=None) -> BeanBeanCheck:
    """``heaps`` heaps (seeds ``check_seed(0)``, ...: calibration/data/seeds.py) at the paper's bean-bean values with ``steel`` (dotted keys or
    ContactParams) on the experiment's repose bench (``repose``: setup keys over it, e.g. tiny heaps in tests)."""
    if not isinstance(heaps, int) or not 1 <= heaps <= 50:
        raise InputError(f"heaps = {heaps!r}: must be an integer in 1-50")
    bb = paper_data()["reference"]["bean_bean"]
    values = {k: float(bb[k.split(".")[1]]) for k in FACTORS}
    try:
        rig = build_rig("repose", {**experiment.repose_setup(), **(repose or {})}, bean=experiment.bean)
    except ValueError as exc:
        raise InputError(f"{experiment.source}: [bench.repose]: {exc}") from None
    bench = experiment.bench_value(rig, OBSERVABLE)
    params = bean_bean_base(steel_values(steel)).with_values(values)
    specs = [RunSpec.of(rig, params, check_seed(i), point=0) for i in range(heaps)]
    runs = runner.run(specs, out_csv=None if out_dir is None else out_dir / "runs-bean-bean-check.csv",
                      label="repose, the paper's bean-bean values")
    angles = runs.values(0, OBSERVABLE)
    if not angles:
        raise CalibrationFailure(f"bean-bean check: every heap failed ({'; '.join(runs.failure_reasons())[:300]})")
    verification = Verification(bench, tuple(angles), tuple(s.seed for s, o in zip(specs, runs.observations) if o.ok),
                                values, OBSERVABLE)
    return BeanBeanCheck(verification, rig.n_seeds, float(bb["simulated_repose_deg"]))
