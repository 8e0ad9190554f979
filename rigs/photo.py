"""The angle of repose from a photo of a scene the pipeline has never seen (``beancal repose-image``).

Brightness alone (the paper's Otsu threshold, rigs/image.py) fails where the table or the wall behind the heap
falls on the beans' side of the threshold: a dark table under light beans was taken into the heap and read 6.8
deg off. What a heap of beans has and a table, a wall or a soft shadow has not is texture: bean edges everywhere
inside it. So the heap is read twice, by brightness and by edge density (edges of bean scale, with long straight
lines, such as the table's edge, left out), and each reading is judged by how heap-like its mask is: a mask that
spans the photo from border to border is the table or the wall, not a heap. When the two readings agree within
AGREE_DEG the answer is certain; when they disagree, or only a doubtful one is left, the answer is flagged
``uncertain`` with the reason, and the user can give the row the heap stands on (``base_row``) instead.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from rigs.image import NoHeapError, check_base_row, flank_angles, heap_mask, measure_repose_angle, save_annotated

AGREE_DEG = 1.0          # two readings within this agree: the answer is certain
SPAN_SHARE = 0.97        # a mask wider than this share of the photo is the table or the wall, not a heap
MAX_FLANK_RMS = 0.04     # flank residual (share of the heap's height) above which a reading is doubtful


def texture_mask(image: np.ndarray, base_row: int | None = None) -> np.ndarray:
    """Mask (uint8 0/255) of the photo's textured region: the energy of a band-pass of bean scale (camera noise
    below it, light and shading above it), without the rows of straight edges across the photo, averaged over a
    window of a few beans, Otsu on it, gaps closed, holes filled, the largest region kept. Above ``base_row``
    only, when given."""
    part = image if base_row is None else image[:base_row]
    gray = cv2.cvtColor(part, cv2.COLOR_BGR2GRAY) if part.ndim == 3 else part
    gray = gray.astype(np.float32)
    h, w = gray.shape
    scale = max(w, h) / 1000.0                       # a bean is some 10-20 px in a photo 1000 px wide
    band = cv2.GaussianBlur(gray, (0, 0), 1.0 * scale) - cv2.GaussianBlur(gray, (0, 0), 4.0 * scale)
    k = max(9, int(round(18 * scale))) | 1
    # A straight edge across the photo (a table's back or front edge, a shelf) is active along most of its row;
    # bean edges are active in patches. Such rows are cleared before the energy is taken (the closing below
    # bridges the few rows of heap they held).
    active = np.abs(band) > 2.0 * float(np.median(np.abs(band))) + 1.0
    lines = np.flatnonzero(active.mean(axis=1) >= 0.6)
    for row in lines:
        band[max(0, row - 2):row + 3] = 0.0
    energy = np.sqrt(np.maximum(cv2.boxFilter(band * band, -1, (k, k)), 0.0))
    scaled = np.clip(255 * energy / max(float(np.percentile(energy, 99.5)), 1e-6), 0, 255).astype(np.uint8)
    # Otsu puts the threshold between the heap's and the background's energy; a symmetric window's response to a
    # straight boundary crosses that midway level at the boundary itself, so the region needs no erosion. Only
    # small gaps are closed (a bean-sized window), and the holes are filled from the border.
    _, binary = cv2.threshold(scaled, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    small = max(3, k // 3) | 1
    binary = cv2.morphologyEx(binary, cv2.MORPH_CLOSE, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (small, small)))
    contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        raise NoHeapError("no textured region: no heap of beans in view")
    largest = max(contours, key=cv2.contourArea)
    if cv2.contourArea(largest) < 0.005 * binary.size:
        raise NoHeapError("the textured region is too small to be a heap")
    mask = np.zeros_like(binary)
    cv2.drawContours(mask, [largest], -1, 255, thickness=cv2.FILLED)
    return mask


def _doubts(mask: np.ndarray, result: dict) -> list[str]:
    """Why a reading does not look like a heap: it spans the photo, or its flanks are not straight lines."""
    out = []
    if result["base_px"] >= SPAN_SHARE * mask.shape[1]:
        out.append("its outline spans the photo from border to border (the table or the wall, not a heap)")
    worst = max(line["rms_px"] for line in result["lines"]) / max(result["height_px"], 1.0)
    if worst > MAX_FLANK_RMS:
        out.append(f"its flanks are not straight (residual {100 * worst:.1f} % of the height)")
    return out


def _reading(name: str, image: np.ndarray, base_row: int | None) -> dict:
    """One reading (brightness or texture): its result, its mask and its doubts; or why it failed."""
    try:
        if name == "brightness":
            result = measure_repose_angle(image, base_row=base_row)
            base = result["base_line_row_px"]
            mask = heap_mask(image if base is None else image[:base])
        else:
            mask = texture_mask(image, base_row)
            result = flank_angles(mask, base_row)
    except (NoHeapError, ValueError) as exc:
        return {"method": name, "failed": str(exc)}
    return {"method": name, "result": result, "mask": mask, "doubts": _doubts(mask, result)}


def measure_photo(image: np.ndarray, *, base_row: int | None = None, annotate: str | Path | None = None) -> dict:
    """The angle of repose of the heap in a photo, read by brightness and by texture and judged; the result of
    ``measure_repose_angle`` with ``method`` (the reading reported), ``uncertain`` (bool), ``why_uncertain`` and
    ``readings`` ({method: angle or the reason it failed}). ``base_row``: the row the heap stands on, if known.

    The answer is certain only when both readings look like a heap and agree within AGREE_DEG (measured on
    generated bench scenes, docs/photos.md: one reading alone, texture especially, was off by up to 3 deg); it is
    then the brightness reading, the paper's method. Otherwise the likelier reading is reported, flagged."""
    check_base_row(base_row, image)   # before either reading crops the photo at it
    readings = [_reading(name, image, base_row) for name in ("brightness", "texture")]
    usable = [r for r in readings if "result" in r]
    if not usable:
        raise NoHeapError("; ".join(f"by {r['method']}: {r['failed']}" for r in readings))
    good = [r for r in usable if not r["doubts"]]
    why = []
    if len(good) == 2 and _same_heap(*good):
        chosen = good[0]
    elif len(good) == 2:
        chosen = good[0]
        why.append(f"brightness and texture read {good[0]['result']['repose_deg']:.1f} and "
                   f"{good[1]['result']['repose_deg']:.1f} deg")
    elif good:
        chosen = good[0]
        other = next(r for r in readings if r is not chosen)
        why.append(f"only the {chosen['method']} reading looks like a heap (by {other['method']}: "
                   f"{other.get('failed') or '; '.join(other['doubts'])})")
    else:
        chosen = min(usable, key=lambda r: len(r["doubts"]))
        why.append(f"no reading looks like a heap ({'; '.join(chosen['doubts'])})")
    if why:
        why.append("give the row the heap stands on (--base-row) or photograph it against a plain backdrop")
    # A warning of either reading stands (a heap cut by the frame is cut whichever reading saw it).
    warnings = list(dict.fromkeys(w for r in [chosen, *usable] for w in r["result"]["warnings"]))
    result = dict(chosen["result"], warnings=warnings, method=chosen["method"], uncertain=bool(why),
                  why_uncertain="; ".join(why),
                  readings={r["method"]: (round(r["result"]["repose_deg"], 3) if "result" in r else r["failed"])
                            for r in readings})
    if annotate is not None:
        save_annotated(image, chosen["mask"], result, annotate)
    return result


def _same_heap(a: dict, b: dict) -> bool:
    """Whether two readings measured about the same heap (angles within AGREE_DEG)."""
    return abs(a["result"]["repose_deg"] - b["result"]["repose_deg"]) <= AGREE_DEG
