"""One KEY=VALUE list parser (calibration/data/keyvalue.py) behind every option that takes one, with one error
shape: `{option} '{entry}': {problem}; expected {form}, e.g. {example}`, exit 2."""
import re

import pytest

from calibration import InputError
from calibration.cli import main
from calibration.data.keyvalue import parse_pairs

SHAPE = re.compile(r"^beancal: error: (\S+(?: \S+)?) '([^']*)': (.+); expected (\S+), e\.g\. (\S+)$", re.M)


def test_pairs_from_one_string_or_a_list():
    assert parse_pairs("a=1, b=2.5", what="--x", example="a=1") == {"a": 1.0, "b": 2.5}
    assert parse_pairs(["a=1", "b=2"], what="--x", example="a=1", value=int) == {"a": 1, "b": 2}
    assert parse_pairs(None, what="--x", example="a=1") == {}
    with pytest.raises(InputError, match=r"--x 'c=1': 'c' is not one of a, b; expected KEY=VALUE, e\.g\. a=1"):
        parse_pairs("a=1,c=1", what="--x", example="a=1", keys=("a", "b"))


@pytest.mark.parametrize("args, option", [
    (["run", "drop", "--set", "drop_height_mm"], "--set"),
    (["sweep", "drop", "--vary", "bean_steel.restitution=0.3:0.6:x"], "--vary"),
    (["fake-lab", "--params", "P", "--effect", "cohesion:strength=lots", "--conditions", "C", "--out", "O"],
     "effect cohesion"),
    (["fake-lab", "--params", "P", "--effect", "none", "--conditions", "C", "--out", "O", "--noise", "rebound_mm"],
     "--noise"),
    (["calibrate", "bean", "--method", "waves", "--runs-per-point", "bed_drop=many"], "--runs-per-point"),
])
def test_every_key_value_option_fails_in_one_shape(args, option, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "P").write_text('{"bean_steel.restitution": 0.5}')
    (tmp_path / "C").write_text("rig,drop_height_mm\ndrop,100\n")
    assert main([*args, "--no-progress"]) == 2
    err = capsys.readouterr().err
    match = SHAPE.search(err)
    assert match and match.group(1) == option, err
