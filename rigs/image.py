"""The angle of repose from a side image of a heap, the paper's method (Fig. 6) in OpenCV.

[base line: the plate's edge, if in view] -> grayscale -> binarise (Otsu, then again with the light evened out)
-> fill holes -> largest outer contour above the base line -> the upper boundary of each flank, leaving out the
top and the toe -> a least-squares line on each flank -> the angle of each flank and their mean.

Works on rendered heaps and on a user's photo, whichever is darker, heap or background. Pixels are taken as
square (a photo must be taken square-on and level; scale does not matter, aspect ratio does). The top edge of
the image must show background: the side of the threshold that fills the top edge is taken as background. In a
bench photo the plate, the table's edge and the floor below the heap are left out by measuring above the base
line (``find_base_line``); a heap that touches the image's border is measured with a warning.
"""
from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np


class NoHeapError(ValueError):
    """The image holds no recognisable heap."""


# A photo's width x height, read from its header before it is decoded: a header that claims more is refused, not
# decoded into gigabytes (a bench camera's photo has tens of megapixels).
MAX_IMAGE_PIXELS = 100_000_000


def read_image(path: str | Path) -> np.ndarray:
    """A photo as a BGR array. ValueError names the file when it is missing, not an image, or claims more than
    MAX_IMAGE_PIXELS in its header."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"image {str(path)!r}: " + ("is a folder; give the file in it" if path.is_dir()
                                                    else "no such file"))
    size = _header_size(path)
    if size is not None and size[0] * size[1] > MAX_IMAGE_PIXELS:
        raise ValueError(f"image {str(path)!r}: its header claims {size[0]} x {size[1]} pixels, more than "
                         f"{MAX_IMAGE_PIXELS:,} (a photo of a heap needs a few million)")
    try:
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    except cv2.error as exc:
        raise ValueError(f"image {str(path)!r}: cannot be decoded ({str(exc).strip().splitlines()[-1]})") from None
    if image is None:
        raise ValueError(f"image {str(path)!r}: not a readable image (PNG, JPEG, TIFF, BMP ...)")
    return image


def _header_size(path: Path) -> tuple[int, int] | None:
    """(width, height) from the image's header without decoding it (Pillow reads headers lazily; it comes with
    matplotlib); None when the header cannot be read (OpenCV then decides)."""
    try:
        from PIL import Image
        Image.MAX_IMAGE_PIXELS = None  # the size is judged here, against MAX_IMAGE_PIXELS
        with Image.open(path) as im:
            return im.size
    except Exception:  # noqa: BLE001 -- any unreadable header: leave the verdict to the decoder
        return None


def encode_png(image: np.ndarray) -> str:
    """A BGR image as base64 PNG text (how a run's side image travels in its metadata and the run cache)."""
    import base64
    ok, png = cv2.imencode(".png", image)
    return base64.b64encode(png.tobytes()).decode() if ok else ""


def decode_png(text: str) -> np.ndarray:
    """The inverse of ``encode_png``."""
    import base64
    return cv2.imdecode(np.frombuffer(base64.b64decode(text), np.uint8), cv2.IMREAD_COLOR)


def _heap_side(gray: np.ndarray) -> np.ndarray:
    """Otsu threshold of ``gray`` with the heap 255 and the background 0 (the top edge is background)."""
    _, binary = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    band = max(2, binary.shape[0] // 50)
    return 255 - binary if binary[:band].mean() > 127 else binary


def _even_light(gray: np.ndarray, background: np.ndarray) -> np.ndarray:
    """``gray`` divided by a plane fitted to its background pixels: light that falls off across a photo (by
    +-30 % or more) would otherwise push one side of the backdrop over the threshold. A plane, not a
    higher-order surface, because it is fitted to the background only and extrapolated under the heap."""
    h, w = gray.shape
    ys, xs = np.mgrid[0:h:4, 0:w:4]
    keep = background[::4, ::4]
    if keep.sum() < 0.05 * keep.size:
        return gray
    design = np.column_stack([np.ones(int(keep.sum())), xs[keep] / w, ys[keep] / h])
    coef, *_ = np.linalg.lstsq(design, gray[::4, ::4][keep].astype(float), rcond=None)
    yy, xx = np.mgrid[0:h, 0:w]
    light = coef[0] + coef[1] * xx / w + coef[2] * yy / h
    mean = float(light.mean())
    if mean <= 0 or np.min(light) <= 0.05 * mean:
        return gray
    return np.clip(gray * (mean / light), 0, 255).astype(np.uint8)


def heap_mask(image: np.ndarray) -> np.ndarray:
    """Binary mask (uint8 0/255) of the heap: Otsu threshold (twice, the second time with the light evened out
    from the background the first found), polarity by the top edge, holes filled, only the largest outer
    contour kept."""
    gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image.astype(np.uint8)
    if float(gray.std()) < 2.0:
        raise NoHeapError("the image is almost uniform: no heap to measure")
    gray = cv2.GaussianBlur(gray, (5, 5), 0)
    binary = _heap_side(gray)
    for _ in range(2):
        background = cv2.erode((binary == 0).astype(np.uint8), np.ones((9, 9), np.uint8)) > 0
        binary = _heap_side(_even_light(gray, background))
    h = binary.shape[0]
    # Fill holes: everything not reachable from the top edge through background is heap.
    flood = binary.copy()
    ff_mask = np.zeros((h + 2, binary.shape[1] + 2), np.uint8)
    for x in range(0, binary.shape[1], max(1, binary.shape[1] // 64)):
        if flood[0, x] == 0:
            cv2.floodFill(flood, ff_mask, (x, 0), 128)
    filled = np.where(flood == 128, 0, 255).astype(np.uint8)
    contours, _ = cv2.findContours(filled, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        raise NoHeapError("no heap found after thresholding")
    largest = max(contours, key=cv2.contourArea)
    area = cv2.contourArea(largest)
    if area < 0.005 * filled.size:
        raise NoHeapError(f"the largest region covers only {100 * area / filled.size:.2f} % of the image: no heap")
    mask = np.zeros_like(filled)
    cv2.drawContours(mask, [largest], -1, 255, thickness=cv2.FILLED)
    return mask


def find_base_line(image: np.ndarray) -> int | None:
    """The image row of the line the heap stands on (the plate's top edge in a bench photo), or None.

    A bench photo shows below the heap the plate's front edge, the table's edge or the floor: bands that may
    fall on the heap's side of the threshold and would be measured as part of it. The base line is found as the
    highest horizontal edge that crosses at least 60 % of the image's width (the heap's toe interrupts it less
    than that; texture, soft shadows and uneven light give no such edge), has a band below it that is even
    along the row (a line behind the heap would have heap below it in the heap's columns), and has a heap
    above it that reaches down to it. The camera must be level to within about half a degree (the edge is
    looked for within +-2 rows). Renders and silhouettes have no such line; they return None.
    """
    gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image.astype(np.uint8)
    g = cv2.GaussianBlur(gray, (5, 5), 0).astype(np.float32)
    h = g.shape[0]
    if h < 40:
        return None
    step = np.zeros_like(g)
    step[2:-2] = np.abs(g[4:] - g[:-4])           # a step of D grey levels reads D at its row
    lo, hi = np.percentile(g, [1, 99])
    contrast = max(float(hi - lo), 1.0)
    strong = (step > max(8.0, 0.12 * contrast)).astype(np.uint8)
    strong = cv2.dilate(strong, np.ones((5, 1), np.uint8))
    crossing = strong.mean(axis=1) >= 0.6
    rows = np.flatnonzero(crossing)
    if rows.size == 0:
        return None
    runs = np.split(rows, np.flatnonzero(np.diff(rows) > 1) + 1)
    mean_step = step.mean(axis=1)
    for run in runs:
        row = int(run[np.argmax(mean_step[run])])
        if row < 0.2 * h or row + 9 > h:
            continue
        band = np.median(g[row + 3:row + 9], axis=0)
        if float(band.std()) > 0.2 * contrast:
            continue                                # the heap (or something else) goes on below this line
        try:
            mask = heap_mask(image[:row])
        except NoHeapError:
            continue
        bottom = int(np.max(np.flatnonzero(mask.any(axis=1))))
        if bottom >= row - 1 - max(3, int(0.02 * h)):
            return row
    return None


def check_base_row(base_row, image: np.ndarray) -> None:
    """A base row a user gives: a whole number of pixels in 10 - the image's rows (above 10 no heap fits), else
    ValueError naming it. Every reading of a photo checks it here, before it crops the image."""
    if base_row is None:
        return
    if isinstance(base_row, bool) or not isinstance(base_row, (int, np.integer)) or not 10 <= base_row <= image.shape[0]:
        raise ValueError(f"base row {base_row!r}: must be a whole number of pixels in 10-{image.shape[0]} "
                         "(the photo's rows, counted from its top)")


def measure_repose_angle(image: np.ndarray, *, trim_top: float = 0.15, trim_toe: float = 0.15,
                         annotate: str | Path | None = None, base_row: int | None = None) -> dict:
    """The angle of repose of the heap in ``image`` (BGR or gray array), by brightness (the paper's method).

    trim_top, trim_toe : fractions of the heap's height left out at the top (the rounded apex) and at the
        toe (the foot where beans roll out); each flank is fitted between them.
    base_row : the row the heap stands on, when the user knows it (a photo's plate edge); else the line the heap
        stands on is looked for (``find_base_line``) and, when none is found, the heap's lowest row is its base.

    Only the part above the base is measured and heights count from it. Returns {"repose_deg": mean of the
    flanks, "flanks_deg": [left, right], "lines": [...], "height_px", "base_px", "ground_row_px",
    "base_line_row_px" (None when no base line was found or given), "warnings": [...]}. Raises NoHeapError when
    no heap is found, ValueError when a flank has too few points. For photos of unknown scenes use
    rigs.photo.measure_photo, which also reads the heap by its texture and says when it is unsure.
    """
    check_base_row(base_row, image)
    base_line = int(base_row) if base_row is not None else find_base_line(image)
    mask = heap_mask(image if base_line is None else image[:base_line])
    result = flank_angles(mask, base_line, trim_top=trim_top, trim_toe=trim_toe)
    if annotate is not None:
        save_annotated(image, mask, result, annotate)
    return result


def flank_angles(mask: np.ndarray, base_line: int | None, *, trim_top: float = 0.15, trim_toe: float = 0.15) -> dict:
    """The flank lines of a heap mask (uint8, 0/255) standing on row ``base_line`` (None: its lowest row):
    each flank's boundary points between ``trim_toe`` and 1 - ``trim_top`` of the height, one least-squares line
    each; the result dict of ``measure_repose_angle`` with each line's RMS residual (px)."""
    h, w = mask.shape
    columns = np.flatnonzero(mask.any(axis=0))
    if columns.size == 0:
        raise NoHeapError("no heap found")
    tops = np.array([np.argmax(mask[:, x] > 0) for x in columns])
    ground = int(np.max(np.flatnonzero(mask.any(axis=1)))) if base_line is None else base_line - 1
    heights = ground - tops
    apex_i = int(np.argmax(heights))
    peak = float(heights[apex_i])
    if peak < 10:
        raise NoHeapError(f"the heap is only {peak:.0f} px high: too flat to measure")
    lo, hi = trim_toe * peak, (1 - trim_top) * peak
    flanks, lines = [], []
    # Left flank: columns left of the apex; right flank: right of it. Use each column's top boundary point.
    apex_x = columns[apex_i]
    for side, sel in (("left", columns < apex_x), ("right", columns > apex_x)):
        xs = columns[sel].astype(float)
        ys = heights[sel].astype(float)
        keep = (ys >= lo) & (ys <= hi)
        if keep.sum() < 5:
            raise ValueError(f"the {side} flank has only {int(keep.sum())} boundary points between the toe and "
                             "the top: the heap is too small or too steep in this image")
        slope, intercept = np.polyfit(xs[keep], ys[keep], 1)
        residual = ys[keep] - (slope * xs[keep] + intercept)
        flanks.append(math.degrees(math.atan(abs(slope))))
        lines.append({"side": side, "slope_px_per_px": float(slope), "intercept_px": float(intercept),
                      "x_range_px": [float(xs[keep].min()), float(xs[keep].max())], "points": int(keep.sum()),
                      "rms_px": float(np.sqrt(np.mean(residual ** 2)))})
    warnings = [f"the heap touches the image's {edge} border: part of it may be outside the frame; "
                "photograph the whole heap with background around it"
                for edge, touches in (("left", columns[0] == 0), ("right", columns[-1] == w - 1),
                                      ("top", bool(mask[0].any()))) if touches]
    return {"repose_deg": float(np.mean(flanks)), "flanks_deg": [float(f) for f in flanks], "lines": lines,
            "height_px": peak, "base_px": float(columns[-1] - columns[0] + 1), "ground_row_px": ground,
            "base_line_row_px": base_line, "warnings": warnings}


def save_annotated(image, mask, result, path) -> Path:
    """The image with the heap contour (green) and the fitted flank lines (red), written atomically."""
    from beans.atomic import atomic_path
    canvas = image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(canvas, contours, -1, (0, 200, 0), 2)
    ground = result["ground_row_px"]
    base_text = ("base line (blue) found in the image" if result["base_line_row_px"] is not None
                 else "no base line in view: the heap's lowest row is its base (blue)")
    cv2.line(canvas, (0, ground), (canvas.shape[1] - 1, ground), (255, 80, 0), 1)
    cv2.putText(canvas, base_text, (10, 50), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 80, 0), 1, cv2.LINE_AA)
    for line, angle in zip(result["lines"], result["flanks_deg"]):
        x0, x1 = line["x_range_px"]
        p0 = (int(x0), int(ground - (line["slope_px_per_px"] * x0 + line["intercept_px"])))
        p1 = (int(x1), int(ground - (line["slope_px_per_px"] * x1 + line["intercept_px"])))
        cv2.line(canvas, p0, p1, (0, 0, 255), 2)
        cv2.putText(canvas, f"{angle:.2f} deg", (p0[0], max(15, p1[1] - 10)), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                    (0, 0, 255), 1, cv2.LINE_AA)
    cv2.putText(canvas, f"repose {result['repose_deg']:.2f} deg", (10, 25), cv2.FONT_HERSHEY_SIMPLEX, 0.7,
                (0, 0, 255), 2, cv2.LINE_AA)
    path = Path(path)
    with atomic_path(path, suffix=".png") as tmp:
        if not cv2.imwrite(str(tmp), canvas):
            raise ValueError(f"cannot write {str(path)!r}")
    return path


def particle_angle(spheres: np.ndarray, radii: np.ndarray, bin_mm: float = 1.5, trim: float = 0.15,
                   max_gap_mm: float = 1.5) -> dict:
    """The angle of repose from bean positions instead of an image (spheres as (N, 3) m, radii (N,) m, in a
    side view's frame): side-view upper envelope of sphere tops in x bins, one line per flank, over
    the connected heap only (a gap in the side view wider than ``max_gap_mm`` ends it)."""
    x = spheres[:, 0] * 1e3
    top = (spheres[:, 2] + radii) * 1e3
    bins = np.floor(x / bin_mm).astype(int)
    keys, which = np.unique(bins, return_inverse=True)
    zs_all = np.full(len(keys), -np.inf)
    np.maximum.at(zs_all, which, top)  # the envelope: the highest sphere top in each bin
    # The heap is the run of occupied bins around the apex without a gap wider than max_gap_mm: beans that
    # rolled away and lie apart are left out, as the image's largest contour leaves them out.
    top_i = int(np.argmax(zs_all))
    gap = max(1, int(math.ceil(max_gap_mm / bin_mm)))
    lo = top_i
    while lo > 0 and keys[lo] - keys[lo - 1] <= gap:
        lo -= 1
    hi = top_i
    while hi < len(keys) - 1 and keys[hi + 1] - keys[hi] <= gap:
        hi += 1
    keys, zs = keys[lo:hi + 1], zs_all[lo:hi + 1]
    xs = (keys + 0.5) * bin_mm
    peak = float(zs.max())
    apex = xs[int(np.argmax(zs))]
    flanks, lower, upper = [], [], []
    for sel in (xs < apex, xs > apex):
        keep = sel & (zs >= trim * peak) & (zs <= (1 - trim) * peak)
        if keep.sum() < 4:
            raise ValueError("too few surface bins on a flank to fit a line")
        slope = np.polyfit(xs[keep], zs[keep], 1)[0]
        flanks.append(math.degrees(math.atan(abs(slope))))
        # The profile: a line on the flank's bins below half the height and one on those above (at least the
        # two lowest / highest bins each), so that a heap with a steep top and a spread toe says so.
        fx, fz = xs[keep], zs[keep]
        order = np.argsort(fz)
        low = fz <= 0.5 * peak
        for half, pick in ((lower, low if low.sum() >= 2 else np.isin(np.arange(len(fz)), order[:2])),
                           (upper, ~low if (~low).sum() >= 2 else np.isin(np.arange(len(fz)), order[-2:]))):
            half.append(math.degrees(math.atan(abs(np.polyfit(fx[pick], fz[pick], 1)[0]))))
    base = xs[zs >= trim * peak]
    return {"repose_deg": float(np.mean(flanks)), "flanks_deg": flanks, "height_mm": peak,
            "radius_mm": float((base.max() - base.min()) / 2), "lower_deg": float(np.mean(lower)),
            "upper_deg": float(np.mean(upper))}

