"""Photo-like images of a heap on a bench, with a known flank angle (for tests/test_image.py).

What a bench photo has and a render has not: a textured backdrop under uneven light, the heap's shadow on the
backdrop, the plate's front edge, the table's edge and the floor below the heap (bands that may take the heap's
side of the threshold), beans as a texture of ellipses with a ragged outline, and JPEG noise. The heap's outline
is a cone of the given flank angle with a rounded apex; its flanks are straight between the apex and the toe,
so the angle an image method should read is the one given.
"""
from __future__ import annotations


import cv2
import numpy as np


def bench_photo(angle_deg: float, *, light_beans: bool = False, seed: int = 0, width: int = 960,
                height: int = 640, base_row: int = 470, base_half_px: int = 330, shadow: bool = True,
                light_gradient: float = 0.15, jpeg_quality: int = 80, skew_right_deg: float | None = None,
                bands: bool = True) -> np.ndarray:
    """An 8-bit BGR 'photo' of a heap whose left flank rises at ``angle_deg`` (and the right flank at
    ``skew_right_deg``, default the same) from the plate's top edge at ``base_row``.

    light_beans: white beans on a dark backdrop (True) or dark beans on a light backdrop (False).
    light_gradient: the light falls from 1 + g on the right to 1 - g on the left (uneven light).
    bands: the plate's front edge, the table's edge and the floor below the base row (else the backdrop goes on).
    """
    rng = np.random.default_rng(seed)
    right_deg = angle_deg if skew_right_deg is None else skew_right_deg
    # Each polarity gets a floor of the beans' side of the threshold (a light table top under white beans, a
    # dark floor under dark ones): the band a naive threshold takes for part of the heap.
    backdrop, bean_lo, bean_hi, floor = (48.0, 185, 240, 175.0) if light_beans else (205.0, 55, 115, 95.0)
    xs = np.arange(width, dtype=float)
    cx = width / 2
    # The heap's outline: a cone from the toe, capped by a rounded apex (a parabola over the top 12 %).
    left = np.tan(np.radians(angle_deg)) * (xs - (cx - base_half_px))
    right = np.tan(np.radians(right_deg)) * ((cx + base_half_px) - xs)
    cone = np.clip(np.minimum(left, right), 0, None)
    cap = 0.88 * cone.max()
    profile = np.where(cone > cap, cap + (cone - cap) * 0.35, cone)
    profile = np.minimum(profile, base_row - 40)

    # The backdrop: smooth texture (blurred noise) under the light.
    img = backdrop + cv2.GaussianBlur(rng.normal(0, 14, (height, width)), (0, 0), 3)
    rows = np.arange(height)[:, None]
    heap_px = (rows < base_row) & (rows >= base_row - profile[None, :])
    if shadow:   # the heap's soft shadow cast on the backdrop behind it, to the right
        cast = np.zeros((height, width), np.float32)
        shifted = np.roll(heap_px, 45, axis=1)
        shifted[:, :45] = False
        cast[shifted] = 1.0
        cast = cv2.GaussianBlur(cast, (0, 0), 12)
        img *= 1.0 - 0.14 * cast
    if bands:
        img[base_row:base_row + 14] = 150 + rng.normal(0, 3, (14, width))          # the plate's front edge
        img[base_row + 14:base_row + 40] = 38 + rng.normal(0, 4, (26, width))      # the table's edge
        img[base_row + 40:] = floor + cv2.GaussianBlur(rng.normal(0, 20, (height - base_row - 40, width)), (0, 0), 2)
    # The beans: a grey heap filled with bean-sized ellipses, and ellipses straddling the outline (a ragged edge).
    img[heap_px] = (bean_lo + bean_hi) / 2
    canvas = img.astype(np.float32)
    inside = np.argwhere(heap_px)
    for _ in range(int(len(inside) / 90)):
        y, x = inside[rng.integers(len(inside))]
        cv2.ellipse(canvas, (int(x), int(y)), (9, 6), float(rng.uniform(0, 180)), 0, 360,
                    float(rng.uniform(bean_lo, bean_hi)), -1)
    for x in range(max(0, int(cx - base_half_px)), min(width, int(cx + base_half_px)), 7):
        top = base_row - profile[x]
        if profile[x] > 8:
            cv2.ellipse(canvas, (x, int(top + rng.integers(-1, 4))), (9, 6), float(rng.uniform(0, 180)), 0, 360,
                        float(rng.uniform(bean_lo, bean_hi)), -1)
    # The light: brighter on the right, a little brighter in the middle.
    light = 1.0 + light_gradient * (2 * xs / width - 1)[None, :] - 0.05 * ((rows - height / 2) / height) ** 2
    canvas = np.clip(canvas * light, 0, 255).astype(np.uint8)
    colour = cv2.merge([canvas, (canvas * 0.97).astype(np.uint8), (canvas * 0.93).astype(np.uint8)])
    ok, jpeg = cv2.imencode(".jpg", colour, [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality])
    return cv2.imdecode(jpeg, cv2.IMREAD_COLOR)
