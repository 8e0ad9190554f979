"""Varied bench scenes of a heap with a known flank angle: the photos a lab takes, not the images the pipeline was
written against (tests/photo_like.py). Seeded; each scene is drawn from a *family*:

- ``dark_wall``: light beans before a dark backdrop on a plate level with it (the renders' polarity)
- ``light_wall``: dark beans before a light backdrop
- ``dark_table``: a table top darker than the wall behind it, a soft shadow under the heap (the case that read 6.8
  deg off at 7db8b0b)
- ``light_table``: a table top lighter than the wall
- ``uneven``: strong side light and vignetting, a hard shadow
- ``kidney``: red-brown beans on a mid-grey table (held out of development)
- ``wallpaper``: a patterned wall behind the heap (held out of development)

The heap's outline is a cone of the given flank angles with a rounded apex; the beans are shaded ellipses, the
outline ragged by a bean. The angle an image method should read is the cone's.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

FAMILIES = ("dark_wall", "light_wall", "dark_table", "light_table", "uneven", "kidney", "wallpaper")
HELD_OUT = ("kidney", "wallpaper")   # never looked at while the pipeline was developed


@dataclass(frozen=True)
class Scene:
    image: np.ndarray       # BGR uint8
    angle_deg: float        # the flank angle (mean of both)
    base_row: int           # the row the heap stands on
    family: str
    seed: int


def _texture(rng, shape, sd, blur):
    return cv2.GaussianBlur(rng.normal(0, sd, shape), (0, 0), blur)


def scene(family: str, seed: int) -> Scene:
    """One scene of ``family`` drawn with ``seed``."""
    if family not in FAMILIES:
        raise ValueError(f"family {family!r}: one of {', '.join(FAMILIES)}")
    rng = np.random.default_rng([FAMILIES.index(family), seed])
    w, h = int(rng.integers(800, 1200)), int(rng.integers(600, 860))
    left_deg, right_deg = rng.uniform(22, 38), rng.uniform(22, 38)
    base_row = int(h * rng.uniform(0.62, 0.78))
    half = int(w * rng.uniform(0.22, 0.34))
    cx = w / 2 + rng.uniform(-0.05, 0.05) * w

    wall, table, beans = {"dark_wall": (45, 50, (185, 240)), "light_wall": (205, 200, (50, 115)),
                          "dark_table": (185, 110, (175, 235)), "light_table": (90, 170, (60, 120)),
                          "uneven": (150, 120, (190, 245)), "kidney": (200, 130, (60, 120)),
                          "wallpaper": (170, 120, (185, 240))}[family]
    wall += rng.uniform(-12, 12)
    table += rng.uniform(-12, 12)
    img = np.full((h, w), float(wall)) + _texture(rng, (h, w), 10, 4)
    if family == "wallpaper":   # a printed pattern: stripes and dots of bean-like scale
        yy, xx = np.mgrid[0:h, 0:w]
        period = rng.uniform(18, 40)
        img += 18 * np.sin(2 * np.pi * (xx + 0.3 * yy) / period) + 10 * np.sin(2 * np.pi * yy / (period * 1.7))
    # The table top: from its back edge (a little above the base row: the camera looks slightly down) to the front.
    back = base_row - int(rng.integers(0, max(1, int(0.06 * h))))
    front = min(h, base_row + int(rng.uniform(0.08, 0.2) * h))
    img[back:front] = table + _texture(rng, (front - back, w), 6, 3)
    img[front:] = rng.uniform(20, 90) + _texture(rng, (h - front, w), 8, 2)     # the table's front and the floor

    xs = np.arange(w, dtype=float)
    cone = np.clip(np.minimum(np.tan(np.radians(left_deg)) * (xs - (cx - half)),
                              np.tan(np.radians(right_deg)) * ((cx + half) - xs)), 0, None)
    cap = 0.86 * cone.max()
    profile = np.minimum(np.where(cone > cap, cap + (cone - cap) * 0.3, cone), base_row - 30)
    rows = np.arange(h)[:, None]
    heap_px = (rows < base_row) & (rows >= base_row - profile[None, :])

    # A soft shadow under and behind the heap (on the table and the wall).
    shadow = cv2.GaussianBlur(np.roll(heap_px, int(rng.integers(10, 60)), axis=1).astype(np.float32), (0, 0),
                              float(rng.uniform(6, 20)))
    under = np.zeros((h, w), np.float32)
    under[base_row - 4:base_row + 10, int(cx - half * 1.05):int(cx + half * 1.05)] = 1.0
    shadow = np.maximum(shadow, cv2.GaussianBlur(under, (0, 0), 8))
    img *= 1.0 - rng.uniform(0.15, 0.35 if family != "uneven" else 0.5) * shadow

    bean_lo, bean_hi = beans
    canvas = img.astype(np.float32)
    canvas[heap_px] = (bean_lo + bean_hi) / 2 - 25
    bean = (int(rng.integers(7, 12)), int(rng.integers(5, 8)))
    inside = np.argwhere(heap_px)
    for _ in range(int(len(inside) / (bean[0] * bean[1] * 1.4))):
        y, x = inside[rng.integers(len(inside))]
        tone = float(rng.uniform(bean_lo, bean_hi))
        angle = float(rng.uniform(0, 180))
        cv2.ellipse(canvas, (int(x), int(y)), bean, angle, 0, 360, tone * 0.72, -1)            # its shaded rim
        cv2.ellipse(canvas, (int(x) - 1, int(y) - 1), (bean[0] - 2, bean[1] - 2), angle, 0, 360, tone, -1)
    for x in range(max(0, int(cx - half)), min(w, int(cx + half)), bean[0]):
        if profile[x] > bean[1] * 2:
            y = int(base_row - profile[x] + rng.integers(-1, 3))
            cv2.ellipse(canvas, (x, y), bean, float(rng.uniform(0, 180)), 0, 360, float(rng.uniform(bean_lo, bean_hi)), -1)

    # The light: a gradient across, vignetting, and for "uneven" a strong side light.
    yy, xx = np.mgrid[0:h, 0:w]
    g = rng.uniform(0.05, 0.2) if family != "uneven" else rng.uniform(0.3, 0.45)
    light = 1.0 + g * (2 * xx / w - 1) * rng.choice([-1, 1])
    light *= 1.0 - rng.uniform(0.05, 0.25 if family == "uneven" else 0.12) * (((xx - w / 2) / w) ** 2 + ((yy - h / 2) / h) ** 2) * 2
    canvas = canvas * light + rng.normal(0, rng.uniform(1.5, 5), (h, w))                       # camera noise
    canvas = np.clip(canvas, 0, 255).astype(np.uint8)
    if family == "kidney":   # red-brown beans: colour, not only tone, tells them from the table
        b, gch, r = canvas * 0.55, canvas * 0.7, np.clip(canvas * 1.25, 0, 255)
        bgr = np.where(heap_px[..., None], np.stack([b, gch, r], axis=-1), np.stack([canvas] * 3, axis=-1))
    else:
        tint = rng.uniform(0.9, 1.0, 3)
        bgr = np.stack([canvas * tint[0], canvas * tint[1], canvas * tint[2]], axis=-1)
    bgr = np.clip(bgr, 0, 255).astype(np.uint8)
    ok, jpeg = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(70, 95))])
    return Scene(cv2.imdecode(jpeg, cv2.IMREAD_COLOR), float((left_deg + right_deg) / 2), base_row, family, seed)
