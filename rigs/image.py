"""The angle of repose from a side image of a heap, the paper's method (Fig. 6) in OpenCV.

grayscale -> binarise (Otsu) -> fill holes -> largest outer contour -> the upper boundary of each flank, leaving
out the top and the toe -> a least-squares line on each flank -> the angle of each flank and their mean.

Works on rendered heaps and on a user's photo, whichever is darker, heap or background. Pixels are taken as square (a photo
must be taken square-on; scale does not matter, aspect ratio does). The top edge of the image must show
background: the side of the threshold that fills the top edge is taken as background.
"""
from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np


class NoHeapError(ValueError):
    """The image holds no recognisable heap."""


def read_image(path: str | Path) -> np.ndarray:
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"image {str(path)!r}: no such file")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ValueError(f"image {str(path)!r}: not a readable image (PNG, JPEG, TIFF, BMP ...)")
    return image


def encode_png(image: np.ndarray) -> str:
    """A BGR image as base64 PNG text (how a run's side image travels in its metadata and the run cache)."""
    import base64
    ok, png = cv2.imencode(".png", image)
    return base64.b64encode(png.tobytes()).decode() if ok else ""


def decode_png(text: str) -> np.ndarray:
    """The inverse of ``encode_png``."""
    import base64
    return cv2.imdecode(np.frombuffer(base64.b64decode(text), np.uint8), cv2.IMREAD_COLOR)


def heap_mask(image: np.ndarray) -> np.ndarray:
    """Binary mask (uint8 0/255) of the heap: Otsu threshold, polarity by the bottom edge, holes filled,
    only the largest outer contour kept."""
    gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image.astype(np.uint8)
    if float(gray.std()) < 2.0:
        raise NoHeapError("the image is almost uniform: no heap to measure")
    gray = cv2.GaussianBlur(gray, (5, 5), 0)
    _, binary = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    h = binary.shape[0]
    band = max(2, h // 50)
    if binary[:band].mean() > 127:  # the top edge is background: make the background 0 and the heap 255
        binary = 255 - binary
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


def measure_repose_angle(image: np.ndarray, *, trim_top: float = 0.15, trim_toe: float = 0.15,
                         annotate: str | Path | None = None) -> dict:
    """The angle of repose of the heap in ``image`` (BGR or gray array).

    trim_top, trim_toe : fractions of the heap's height left out at the top (the rounded apex) and at the
        toe (the foot where beans roll out); each flank is fitted between them.

    Returns {"repose_deg": mean of the flanks, "flanks_deg": [left, right], "lines": [...], "height_px",
    "base_px"}. Raises NoHeapError when no heap is found, ValueError when a flank has too few points.
    """
    mask = heap_mask(image)
    h, w = mask.shape
    columns = np.flatnonzero(mask.any(axis=0))
    tops = np.array([np.argmax(mask[:, x] > 0) for x in columns])
    ground = int(np.max(np.flatnonzero(mask.any(axis=1))))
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
        flanks.append(math.degrees(math.atan(abs(slope))))
        lines.append({"side": side, "slope_px_per_px": float(slope), "intercept_px": float(intercept),
                      "x_range_px": [float(xs[keep].min()), float(xs[keep].max())], "points": int(keep.sum())})
    result = {"repose_deg": float(np.mean(flanks)), "flanks_deg": [float(f) for f in flanks], "lines": lines,
              "height_px": peak, "base_px": float(columns[-1] - columns[0] + 1), "ground_row_px": ground}
    if annotate is not None:
        save_annotated(image, mask, result, annotate)
    return result


def save_annotated(image, mask, result, path) -> Path:
    """The image with the heap contour (green) and the fitted flank lines (red), written atomically."""
    from beans.atomic import atomic_path
    canvas = image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(canvas, contours, -1, (0, 200, 0), 2)
    ground = result["ground_row_px"]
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
    env = {}
    for b, t in zip(bins, top):
        env[b] = max(env.get(b, -1.0), t)
    keys = np.array(sorted(env))
    zs_all = np.array([env[k] for k in keys])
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
    flanks = []
    for sel in (xs < apex, xs > apex):
        keep = sel & (zs >= trim * peak) & (zs <= (1 - trim) * peak)
        if keep.sum() < 4:
            raise ValueError("too few surface bins on a flank to fit a line")
        slope = np.polyfit(xs[keep], zs[keep], 1)[0]
        flanks.append(math.degrees(math.atan(abs(slope))))
    base = xs[zs >= trim * peak]
    return {"repose_deg": float(np.mean(flanks)), "flanks_deg": flanks, "height_mm": peak,
            "radius_mm": float((base.max() - base.min()) / 2)}

