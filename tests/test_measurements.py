"""Measurement files: validated whole, every error naming the row and the column."""
import pytest

from calibration.data.measurements import load_conditions, load_measurements, paper_measurements

GOOD = "rig,observable,value,replicate,drop_height_mm,incline_deg\n" \
       "drop,rebound_mm,70.1,1,360,\ndrop,rebound_mm,72.3,2,360,\nroll,roll_distance_mm,230,1,,30\n"


def _write(tmp_path, text, name="m.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_loads_and_groups(tmp_path):
    m = load_measurements(_write(tmp_path, GOOD))
    assert len(m.groups) == 2
    (cond, obs), values = next(iter(m.groups.items()))
    assert cond.rig == "drop" and cond.as_dict() == {"drop_height_mm": 360.0} and list(values) == [70.1, 72.3]


@pytest.mark.parametrize("text,needle", [
    ("rig,observable,value\nlathe,rebound_mm,1\n", "row 2, column 'rig': unknown rig 'lathe'"),
    ("rig,observable,value\ndrop,bounce,1\n", "row 2, column 'observable': 'bounce' is not an observable of rig 'drop'"),
    ("rig,observable,value,colour\ndrop,rebound_mm,1,red\n", "unknown column 'colour'"),
    ("rig,observable,value\ndrop,rebound_mm,seventy\n", "row 2, column 'value' = 'seventy': must be a number"),
    ("rig,observable,value,drop_height_mm\ndrop,rebound_mm,70,1\n", "row 2: condition outside what rig 'drop' accepts"),
    ("rig,observable,value,incline_deg\ndrop,rebound_mm,70,30\n", "row 2, column 'incline_deg': not a setup key of rig 'drop'"),
    ("rig,observable\ndrop,rebound_mm\n", "missing column 'value'"),
])
def test_errors_name_row_and_column(tmp_path, text, needle):
    with pytest.raises(ValueError) as err:
        load_measurements(_write(tmp_path, text))
    assert needle in str(err.value)


def test_a_bad_last_row_loads_nothing(tmp_path):
    with pytest.raises(ValueError, match="row 5"):
        load_measurements(_write(tmp_path, GOOD + "drop,rebound_mm,x,3,360,\n"))


def test_paper_data_in_this_form():
    m = paper_measurements()
    values = {obs: float(v[0]) for (c, obs), v in m.groups.items()}
    assert values == {"rebound_mm": 71.0, "slide_angle_deg": 24.15, "roll_distance_mm": 237.2}


def test_conditions_file(tmp_path):
    conds = load_conditions(_write(tmp_path, "rig,release_mm,incline_deg\nroll,25,30\nroll,50,\n", "c.csv"))
    assert [c.as_dict() for c in conds] == [{"release_mm": 25.0, "incline_deg": 30.0}, {"release_mm": 50.0}]
    with pytest.raises(ValueError, match="row 2, column 'release_mm'"):
        load_conditions(_write(tmp_path, "rig,release_mm\ndrop,25\n", "c2.csv"))
