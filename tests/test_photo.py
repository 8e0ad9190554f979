"""Heap photos of scenes the pipeline was not written against (tests/scenes.py): read by brightness and by texture,
certain only when both agree, flagged otherwise (rigs/photo.py). The rates over 140 scenes, held-out families
apart, are measured by bench/bench_photos.py (docs/photos.md); these are the regressions."""
import json

import cv2
import pytest

from calibration.cli import main
from rigs.image import measure_repose_angle
from rigs.photo import AGREE_DEG, measure_photo
from tests.photo_like import bench_photo
from tests.scenes import FAMILIES, HELD_OUT, scene

DEVELOPMENT = [f for f in FAMILIES if f not in HELD_OUT]


@pytest.mark.parametrize("family", DEVELOPMENT)
def test_an_answer_is_certain_only_when_it_is_within_a_degree(family):
    """The promise the flag makes: an unflagged angle is within 1 deg of the heap's (the two readings agree within
    AGREE_DEG, and on these scenes that has never hidden a larger error); a flagged one is still an estimate,
    within 5 deg."""
    for seed in range(3):
        s = scene(family, seed)
        result = measure_photo(s.image)
        error = abs(result["repose_deg"] - s.angle_deg)
        assert error <= 5.0, (family, seed, result["readings"])
        if not result["uncertain"]:
            assert error <= 1.0, (family, seed, result["readings"])


def test_a_dark_table_under_light_beans_is_no_longer_taken_into_the_heap():
    """At 7db8b0b a table darker than the wall read 24.5 deg for a 31.3 deg heap (brightness alone took the table
    into the outline); texture tells the beans from it."""
    s = scene("dark_table", 0)
    brightness = measure_repose_angle(s.image)["repose_deg"]
    photo = measure_photo(s.image)
    assert abs(brightness - s.angle_deg) > 10                       # the old way, still wrong
    assert abs(photo["repose_deg"] - s.angle_deg) < 1.5 and photo["method"] == "texture"
    assert photo["uncertain"] and "texture" in photo["why_uncertain"]  # one reading only: said so


def test_a_clean_image_reads_as_the_paper_method_does_and_is_certain():
    image = bench_photo(30.0, seed=2)
    photo, plain = measure_photo(image), measure_repose_angle(image)
    assert not photo["uncertain"] and photo["method"] == "brightness"
    assert photo["repose_deg"] == plain["repose_deg"] and abs(photo["readings"]["texture"] - 30.0) < AGREE_DEG + 0.5


def test_the_user_can_give_the_base_row(tmp_path, capsys):
    s = scene("light_table", 3)
    photo = tmp_path / "heap.png"
    cv2.imwrite(str(photo), s.image)
    assert main(["repose-image", str(photo), "--base-row", str(s.base_row), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["base_line_row_px"] == s.base_row and set(out["readings"]) == {"brightness", "texture"}
    assert "uncertain" in out and "why_uncertain" in out
    assert main(["repose-image", str(photo), "--base-row", "5"]) == 2
    assert "base row 5: must be a whole number of pixels in 10-" in capsys.readouterr().err
