"""Property-based fuzzing of every reader of user files (hypothesis): a mutated measurement CSV, params JSON,
experiment TOML or design table is either read with the same numbers or refused as bad input (InputError, exit 2,
naming the place), never a traceback and never read as other numbers. Tiny and fast: no simulation."""
import json
import math
import tempfile
from pathlib import Path
from importlib import resources

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from calibration.data.experiment import Experiment
from calibration.data.measurements import load_measurements
from calibration.data.params import load_params
from calibration.errors import InputError
from calibration.paper.rsm_fit import rsm_fit
from calibration.paper.steel_plan import paper_steps

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
VALID_CSV = ("rig,observable,value,replicate,drop_height_mm\n"
             "drop,rebound_mm,70.5,1,360\ndrop,rebound_mm,68,2,360\nslide,slide_angle_deg,24.2,1,\n")
TRICKY = ["", " ", "nan", "inf", "-inf", "1e308", "1e309", "-1", "0", "1_0", "0x10", "٣", "abc", "\"", ",", ";",
          "70,5", "\ufeff", "\x00", "9" * 400, "drop", "roll", "repose_deg", "NaN", "True", "[]", "{}"]


# One folder for every example's file, removed when the test process ends (hypothesis examples cannot take
# pytest's function-scoped tmp_path).
_FILES = tempfile.TemporaryDirectory(prefix="beancal-fuzz-")


def _write(text: str, suffix: str, binary: bool = False) -> Path:
    fd, name = tempfile.mkstemp(suffix=suffix, dir=_FILES.name)
    with open(fd, "wb" if binary else "w", encoding=None if binary else "utf-8", errors=None if binary else "surrogatepass",
              newline="") as fh:
        fh.write(text)
    return Path(name)


def _mutate(text: str, edits) -> str:
    for kind, position, token in edits:
        i = position % (len(text) + 1)
        if kind == "insert":
            text = text[:i] + token + text[i:]
        elif kind == "delete":
            text = text[:i] + text[i + len(token) + 1:]
        else:
            text = text[:i] + token + text[i + 1:]
    return text


EDITS = st.lists(st.tuples(st.sampled_from(["insert", "delete", "replace"]), st.integers(0, 10_000),
                           st.sampled_from(TRICKY) | st.text(max_size=4)), min_size=1, max_size=4)


def _read_right_or_refused(text: str) -> None:
    """A measurement file is read with every value inside what its bench could measure, or refused naming it."""
    path = _write(text, ".csv")
    try:
        measured = load_measurements(path)
    except InputError as exc:
        assert str(path.name) in str(exc) or str(path) in str(exc)
        return
    for (cond, obs), values in measured.groups.items():
        bounds = cond.make_rig().measurement_bounds().get(obs)
        assert all(math.isfinite(v) and (bounds is None or bounds.violation(v) is None) for v in values)


@FUZZ
@given(EDITS)
def test_a_mutated_measurement_csv_is_read_right_or_refused(edits):
    _read_right_or_refused(_mutate(VALID_CSV, edits))


@FUZZ
@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.sampled_from(TRICKY),
                 st.text(max_size=6)))
def test_a_measured_value_is_accepted_exactly_when_a_bench_could_have_measured_it(cell):
    path = _write(f"rig,observable,value,drop_height_mm\ndrop,rebound_mm,{cell},360\n", ".csv")
    try:
        expected = float(cell.strip())
        plausible = "_" not in cell and math.isfinite(expected) and 0 <= expected <= 360 and "," not in cell
    except ValueError:
        plausible = False
    if plausible:
        (_, values), = load_measurements(path).groups.items()
        assert list(values) == [expected]
    else:
        with pytest.raises(InputError, match="row 2"):
            load_measurements(path)


JSON_VALUES = st.recursive(st.none() | st.booleans() | st.floats(allow_nan=False) | st.integers() | st.text(max_size=5),
                           lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner,
                                                                                        max_size=3), max_leaves=10)
KEYS = st.sampled_from(["bean_steel.restitution", "bean_steel.static_friction", "bean_bean.rolling_friction",
                        "effects.air_drag.cd", "params", "x", ""])


@FUZZ
@given(st.dictionaries(KEYS, JSON_VALUES | st.floats(0, 1), max_size=4) | JSON_VALUES)
def test_any_json_is_a_params_file_or_refused(data):
    path = _write(json.dumps(data), ".json")
    try:
        params = load_params(path)
    except InputError as exc:
        assert str(path) in str(exc)
        return
    given_values = data.get("params", data) if isinstance(data, dict) else {}
    for key, value in (given_values if isinstance(given_values, dict) else {}).items():
        if not key.startswith("effects."):
            assert params.get(key) == pytest.approx(float(value))  # read as given, never other numbers


@FUZZ
@given(EDITS)
def test_mutated_json_text_is_a_params_file_or_refused(edits):
    path = _write(_mutate('{"params": {"bean_steel.restitution": 0.47, "bean_steel.static_friction": 0.45}}', edits),
                  ".json")
    try:
        load_params(path)
    except InputError as exc:
        assert str(path) in str(exc)


TOML_VALUES = st.sampled_from(["0", "-3", "1e9", "nan", "inf", "95", "0.001", "\"71\"", "[71.0]", "true", "{}",
                               "1_000", "360"])
BENCH_KEYS = ["drop_height_mm", "rebound_mm", "slide_angle_deg", "incline_deg", "release_mm", "roll_distance_mm"]


@FUZZ
@given(st.dictionaries(st.sampled_from(BENCH_KEYS), TOML_VALUES, min_size=1, max_size=3),
       st.sampled_from(["", "[calibration.bean_steel.restitution]\nlevels = {v}\n",
                        "[calibration.bean_steel.rolling_friction]\nrepeats = {v}\n"]), TOML_VALUES)
def test_an_experiment_file_is_checked_whole_or_refused(bench, extra, value):
    lines = {"drop_height_mm": 360, "rebound_mm": 71.0, "slide_angle_deg": 24.15, "incline_deg": 30,
             "release_mm": 50, "roll_distance_mm": 237.2}
    tables = {"drop": ["drop_height_mm", "rebound_mm"], "slide": ["slide_angle_deg"],
              "roll": ["incline_deg", "release_mm", "roll_distance_mm"]}
    text = "".join(f"[bench.{rig}]\n" + "".join(f"{k} = {bench.get(k, lines[k])}\n" for k in keys)
                   for rig, keys in tables.items()) + extra.format(v=value)
    path = _write(text, ".toml")
    try:
        steps = paper_steps(Experiment.load(path))
    except InputError as exc:
        assert str(path) in str(exc)
        return
    assert [s.rig for s in steps] == ["drop", "slide", "roll"]
    assert all(0 < s.measured for s in steps) and steps[0].measured <= steps[0].setup["drop_height_mm"]


@FUZZ
@given(st.lists(st.lists(st.sampled_from(["1", "2", "3", "0.5", "-1", "nan", "", "x", "1e308", "4", "5"]),
                         min_size=3, max_size=3), min_size=0, max_size=12))
def test_any_design_table_is_fitted_or_refused(rows):
    path = _write("A,B,y\n" + "".join(",".join(r) + "\n" for r in rows), ".csv")
    try:
        fit = rsm_fit(str(path), ["A", "B"], "y")
    except InputError as exc:
        assert str(path) in str(exc)
        return
    assert fit.runs == len(rows) and all(math.isfinite(c) for c in fit.model.coef_.values())


BEAN_BEAN_CSV = resources.files("beancal_assets").joinpath("bean_bean_bench_template.csv").read_text()


@FUZZ
@given(EDITS)
def test_a_mutated_bean_bean_template_is_read_right_or_refused(edits):
    """The bed tests' readings (issue 44's bed roll and sled among them) under the same property as the drops."""
    _read_right_or_refused(_mutate(BEAN_BEAN_CSV, edits))


@FUZZ
@given(st.floats(allow_nan=True, allow_infinity=True))
def test_a_roll_time_is_accepted_exactly_when_a_bed_roll_could_give_it(t):
    # 150 mm down 35 deg: no faster than a frictionless slide, sqrt(2 d / (g sin beta)) = 0.2286 s; a roll slower
    # than the rig's max_time_s (5 s) is a failed run, not a reading.
    path = _write(f"rig,observable,value,incline_deg,run_mm\nbed_roll,roll_time_s,{t!r},35,150\n", ".csv")
    fastest = math.sqrt(2 * 0.150 / (9.81 * math.sin(math.radians(35))))
    if math.isfinite(t) and fastest <= t <= 5.0:
        (_, values), = load_measurements(path).groups.items()
        assert list(values) == [t]
    else:
        with pytest.raises(InputError, match="row 2"):
            load_measurements(path)
