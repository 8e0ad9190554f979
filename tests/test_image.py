"""The image pipeline (rigs/image.py) on synthetic heaps of known slope, and `beancal repose-image`.

Synthetic heap: a symmetric trapezoid-topped cone drawn at a known flank angle, with a ragged edge (each
boundary column moved by up to +-3 px), Gaussian pixel noise (sd 12 grey levels), holes inside the heap (the
gaps between beans in a photo) and a rounded apex. Tolerance 0.5 deg (the issue's): the raggedness is random
with zero mean along a flank of ~300 px, so the least-squares slope error is ~0.1 deg; 0.5 deg leaves room
for the trims landing on different columns.
"""
import json
import math

import cv2
import numpy as np
import pytest

from calibration.cli import main
from rigs.image import NoHeapError, measure_repose_angle, read_image


def synthetic_heap(angle_deg, *, dark_heap=True, seed=0, width=900, height=420, base_half=380, ragged_px=3,
                   noise=12.0, holes=25):
    rng = np.random.default_rng(seed)
    bg, fg = (235, 45) if dark_heap else (30, 210)
    img = np.full((height, width), bg, np.float64)
    ground = height - 40
    cx = width // 2
    slope = math.tan(math.radians(angle_deg))
    peak = min(base_half * slope, ground - 30)
    xs = np.arange(width)
    prof = np.clip((base_half - np.abs(xs - cx)) * slope, 0, None)
    prof = np.minimum(prof, peak)                         # flat-topped where the cone would leave the frame
    prof = np.where(prof > 0, prof + rng.integers(-ragged_px, ragged_px + 1, width), 0)
    for x in xs:
        if prof[x] > 0:
            img[int(ground - prof[x]):ground, x] = fg
    img[ground:, :] = fg * 0.3 + bg * 0.7                 # a floor band of another grey below the heap
    for _ in range(holes):                                # gaps between beans: background-coloured specks
        hx = int(rng.integers(cx - base_half // 2, cx + base_half // 2))
        top = ground - prof[hx]
        hy = int(rng.integers(int(top + 0.3 * (ground - top)) + 1, ground - 3)) if ground - top > 20 else ground - 3
        cv2.circle(img, (hx, hy), int(rng.integers(2, 6)), bg, -1)
    img += rng.normal(0, noise, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


@pytest.mark.parametrize("angle", [20.0, 31.28, 40.0])
@pytest.mark.parametrize("dark_heap", [True, False])
def test_known_slope_within_half_a_degree(angle, dark_heap):
    result = measure_repose_angle(synthetic_heap(angle, dark_heap=dark_heap, seed=int(angle)))
    assert abs(result["repose_deg"] - angle) < 0.5, result
    # Each flank alone has half the points of the mean, so its slope error is ~1.4x larger: 0.75 deg.
    assert all(abs(f - angle) < 0.75 for f in result["flanks_deg"]), result["flanks_deg"]


def test_asymmetric_heap_gives_each_flank():
    img = synthetic_heap(25.0, ragged_px=0, noise=0, holes=0)
    # Make the right flank steeper: redraw the right half at 35 deg.
    right = synthetic_heap(35.0, ragged_px=0, noise=0, holes=0, base_half=380)
    ground = img.shape[0] - 40
    cx = img.shape[1] // 2
    left_peak = 380 * math.tan(math.radians(25))
    # Keep the right heap only up to the left heap's peak so the apex is shared.
    right[: int(ground - left_peak), :] = img[0, 0]
    img[:, cx:] = right[:, cx:]
    left, right_angle = measure_repose_angle(img)["flanks_deg"]
    assert abs(left - 25.0) < 0.5 and abs(right_angle - 35.0) < 0.5


def test_colour_image_and_annotation(tmp_path):
    img = cv2.cvtColor(synthetic_heap(30.0), cv2.COLOR_GRAY2BGR)
    out = tmp_path / "ann.png"
    result = measure_repose_angle(img, annotate=out)
    assert abs(result["repose_deg"] - 30.0) < 0.5
    annotated = cv2.imread(str(out))
    assert annotated.shape == img.shape
    # The fitted lines are drawn in red: some pixels must be strongly red.
    red = (annotated[:, :, 2] > 200) & (annotated[:, :, 1] < 80) & (annotated[:, :, 0] < 80)
    assert red.sum() > 100


def test_no_heap_is_an_error():
    with pytest.raises(NoHeapError, match="uniform"):
        measure_repose_angle(np.full((200, 300), 128, np.uint8))
    speck = np.full((400, 600), 230, np.uint8)
    cv2.circle(speck, (300, 200), 3, 20, -1)
    with pytest.raises(NoHeapError):
        measure_repose_angle(speck)


def test_unreadable_files(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        read_image(tmp_path / "missing.png")
    bad = tmp_path / "bad.png"
    bad.write_text("not an image")
    with pytest.raises(ValueError, match="not a readable image"):
        read_image(bad)


def test_cli_repose_image(tmp_path, capsys):
    photo = tmp_path / "heap.png"
    cv2.imwrite(str(photo), synthetic_heap(28.0, dark_heap=False))
    assert main(["repose-image", str(photo), "--json", "--annotate", str(tmp_path / "a.png")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert abs(out["repose_deg"] - 28.0) < 0.5 and len(out["flanks_deg"]) == 2
    assert (tmp_path / "a.png").is_file()
    bad = tmp_path / "x.png"
    bad.write_bytes(b"\x00\x01")
    assert main(["repose-image", str(bad)]) == 2
    assert "not a readable image" in capsys.readouterr().err
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((100, 100), 200, np.uint8))
    assert main(["repose-image", str(blank)]) == 2
    assert "no heap" in capsys.readouterr().err


# Photo-like images (tests/photo_like.py): textured backdrop, uneven light, the heap's shadow, the plate's front
# edge, the table's edge and a floor of the beans' side of the threshold below, bean texture, JPEG noise. The
# tolerance is the 1 deg on each flank: the outline is ragged by bean-sized ellipses (~6 px) along
# flanks of ~250 px, which moves a least-squares slope by a few tenths of a degree (0.56 deg worst over 40
# seeded images when this was written).

from tests.photo_like import bench_photo      # noqa: E402


@pytest.mark.parametrize("light_beans", [False, True])
@pytest.mark.parametrize("angle", [22.0, 31.3, 40.0])
def test_bench_photo_measured_above_its_base_line(angle, light_beans):
    photo = bench_photo(angle, light_beans=light_beans, seed=int(angle))
    result = measure_repose_angle(photo)
    assert result["base_line_row_px"] == 470           # the plate's top edge, where the generator put it
    assert all(abs(f - angle) < 1.0 for f in result["flanks_deg"]), result["flanks_deg"]
    assert result["warnings"] == []


def test_bench_photo_the_way_it_failed_before():
    """The issue's case: a 31.3 deg heap whose floor band took the heap's side of the threshold read ~24 deg
    (7 deg off) before the base line was looked for; light falling off by +-30 % pushed a third of the
    backdrop over the threshold. Both must now read within 1 deg, and an asymmetric heap keeps its flanks."""
    for photo in (bench_photo(31.3, seed=1), bench_photo(31.3, seed=1, light_gradient=0.3, jpeg_quality=40),
                  bench_photo(31.3, light_beans=True, seed=2, light_gradient=0.3)):
        assert all(abs(f - 31.3) < 1.0 for f in measure_repose_angle(photo)["flanks_deg"])
    left, right = measure_repose_angle(bench_photo(28.0, seed=4, skew_right_deg=36.0))["flanks_deg"]
    assert abs(left - 28.0) < 1.0 and abs(right - 36.0) < 1.0


def test_heap_touching_the_border_is_warned_and_base_annotated(tmp_path):
    out = tmp_path / "ann.png"
    result = measure_repose_angle(bench_photo(20.0, seed=1, base_half_px=520), annotate=out)
    assert {w.split("'s ")[1].split()[0] for w in result["warnings"]} == {"left", "right"}
    annotated = cv2.imread(str(out))
    # The base line is drawn in blue across the image at the row found.
    row = annotated[result["ground_row_px"]]
    blue = (row[:, 0] > 200) & (row[:, 2] < 80)
    assert blue.mean() > 0.5
    # A floor band of another grey is a base line (at the ground row 380, to the pixel the edge filter can
    # place it); a silhouette on white with nothing below the heap has none, and its lowest row is its base.
    assert abs(measure_repose_angle(synthetic_heap(30.0, base_half=200))["base_line_row_px"] - 380) <= 1
    bare = synthetic_heap(30.0, base_half=200, noise=0)
    bare[380:] = bare[0, 0]
    result = measure_repose_angle(bare)
    assert result["base_line_row_px"] is None and abs(result["repose_deg"] - 30.0) < 0.5


def test_cli_repose_image_prints_warnings(tmp_path, capsys):
    photo = tmp_path / "wide.jpg"
    cv2.imwrite(str(photo), bench_photo(20.0, seed=1, base_half_px=520))
    assert main(["repose-image", str(photo)]) == 0
    captured = capsys.readouterr()
    assert "touches the image's left border" in captured.err
    assert main(["repose-image", str(photo), "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["warnings"]) == 2
