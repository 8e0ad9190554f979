"""`beancal reproduce`'s default path on a tiny world: a 3-level, 1-repeat bean-steel calibration, the paper
check, and the bean-bean check on two 30-bean heaps (the default runs four of the bench's 1000-bean heaps:
docs/bean-steel-uncertainty.md). The report's sections, its JSON, its figures and its honesty about what was calibrated."""
import json
import re
from pathlib import Path

import pytest

from calibration.bean_bean.problem import FACTORS
from calibration.cli import main
from calibration.data.experiment import Experiment
from calibration.reproduce.reproduce import DEFAULT_CHECK_HEAPS, reproduce
from calibration.run.runner import Runner
from calibration.stats.rules import summarize
from tests.helpers import STEEL, TINY_REPOSE

SMALL_STEEL = {k: {"levels": 3, "repeats": 1} for k in STEEL}


@pytest.fixture(scope="module")
def checked(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce-check")
    result = reproduce(Experiment.paper(), Runner(out / "cache", jobs=1, progress=False), out=out,
                       steel_overrides=SMALL_STEEL, bean_bean_check=2, check_repose=TINY_REPOSE)
    return out, result.to_dict()


def test_the_default_is_the_check_and_calibrates_no_bean_bean_value(checked):
    out, result = checked
    assert result["method"] == "check" and result["bean"] is None
    assert set(result["params"]) == set(STEEL) | set(FACTORS)
    for k in FACTORS:   # the paper's values, said to be the paper's
        assert "not calibrated" in result["params_source"][k]
    bb = {"bean_bean.restitution": 0.39, "bean_bean.static_friction": 0.53, "bean_bean.rolling_friction": 0.092}
    assert {k: result["params"][k] for k in FACTORS} == bb
    for k in STEEL:
        assert result["params_source"][k].startswith("calibrated here")
        assert result["params"][k] == result["steel"]["params"][k]


def test_the_check_is_the_repose_verification_with_its_ci(checked):
    out, result = checked
    check = result["bean_bean_check"]
    assert set(check) >= {"params", "n_seeds", "mean", "sd", "n", "ci95", "relative_error"}
    assert check["n_seeds"] == TINY_REPOSE["n_seeds"] and 1 <= check["n"] <= 2
    # Recomputed from the heaps it lists: the shared summary rule and the error against the bench's 31.28 deg.
    s = summarize(check["angles_deg"])
    assert check["mean"] == pytest.approx(s.mean)
    assert check["relative_error"] == pytest.approx(abs(s.mean - 31.28) / 31.28)
    assert (check["ci95"] is None) == (check["n"] == 1)
    if check["ci95"] is not None:
        assert check["ci95"] == pytest.approx(list(s.ci95))
    repose = result["verification"]["repose"]
    assert repose["mean"] == pytest.approx(check["mean"]) and repose["n"] == check["n"]
    for v in result["verification"].values():
        assert set(v) >= {"bench", "mean", "sd", "n", "ci95", "relative_error"}


def test_the_report_says_what_ran_and_how_to_calibrate_for_real(checked):
    out, result = checked
    report = (out / "report.md").read_text()
    for section in ("## Side by side", "## Verifications", "## Parameters", "## The paper's bean-bean values on heaps "
                    "of 30 beans", "## The paper's Table 4 reanalysed", "## Calibrating the bean-bean parameters",
                    "## Paper check", "## Figures"):
        assert section in report, section
    assert "**not** calibrated by this run" in report
    assert "`beancal reproduce --method paper`" in report and "4 h 21 min" in report and "--scheduler" in report
    # Table 4 reanalysed: Table 5 comes back, eq. (13)'s BC misprint is flagged term by term.
    assert "Table 5 is reproduced from Table 4" in report
    assert re.search(r"\| BC \| 459\.99 \| 455\.99 \*\*differs\*\* \|", report)
    # Every verification row carries a CI column beside its error.
    rows = [line for line in report.splitlines() if line.startswith(("| drop |", "| slide |", "| roll |", "| repose |"))]
    assert len(rows) == 4 and all(line.count("|") == 11 for line in rows)
    assert all(line.endswith(("| passed |", "| **FAILED** |", "| - |")) for line in rows)
    saved = json.loads((out / "reproduce.json").read_text())
    assert saved["params"] == result["params"] and saved["version"] and saved["bean"] is None
    # Figures: the steel curves, the check and the paper's Table 4 surfaces; every link resolves.
    names = {Path(f).name for f in result["figures"]}
    assert "bean-bean-check.png" in names and "predicted_vs_actual.png" in names
    assert sum(n.startswith("surface_") for n in names) == 3
    links = re.findall(r"!\[[^\]]*\]\(([^)]*)\)", report)
    assert len(links) == len(result["figures"]) and all((out / link).is_file() for link in links)
    # Nothing in the report calls a 250-bean heap a calibration.
    assert "250" not in report


def test_the_default_check_is_four_heaps_and_zero_is_refused():
    assert DEFAULT_CHECK_HEAPS == 4
    from calibration.errors import InputError
    with pytest.raises(InputError, match="bean_bean_check = 0: must be a number of heaps in 1-50"):
        reproduce(Experiment.paper(), Runner("/nonexistent", jobs=1, progress=False), out=Path("/nonexistent"),
                  bean_bean_check=0)
    with pytest.raises(InputError, match="preset = 'fast': must be one of paper, small-heaps, smoke"):
        reproduce(Experiment.paper(), Runner("/nonexistent", jobs=1, progress=False), out=Path("/nonexistent"),
                  preset="fast")


def test_the_json_of_the_cli_has_the_check(tmp_path, capsys, monkeypatch):
    """`reproduce --json` prints the check and where the values came from (the reproduction is stubbed: the
    library's own output is tested above)."""
    import sys
    module = sys.modules["calibration.reproduce.reproduce"]   # the package re-exports the function under this name
    calls = {}

    class Stub:
        def to_dict(self):
            return {"method": "check", "params": {"a": 1.0}, "params_source": {"a": "x"}, "verification": {}, "warnings": [],
                    "bean_bean_check": {"n": 4}, "version": "v"}

    def fake(experiment, runner, **kw):
        calls.update(kw)
        return Stub()
    monkeypatch.setattr(module, "reproduce", fake)
    assert main(["reproduce", "--json", "--out", str(tmp_path / "o"), "--no-progress"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["bean_bean_check"] == {"n": 4} and printed["params_source"] == {"a": "x"}
    assert calls["method"] == "check" and calls["preset"] == "paper" and calls["bean_bean_check"] is None
    assert calls["seed_stream"] == 0 and printed["warnings"] == []
