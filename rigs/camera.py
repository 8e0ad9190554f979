"""Side views of a settled heap: PyBullet's TinyRenderer camera and an exact orthographic silhouette of the spheres.

Both give the images rigs/image.py measures; ``view_coordinates`` turns the heap so that a view from any azimuth
is a view along +y.
"""
from __future__ import annotations

import math

import numpy as np


def _frame(spheres, radii):
    """The photographer's framing of a heap (mm): half-span in x and height; runaway beans more than six heap
    heights (at least 60 mm) from the axis are left out of the frame."""
    xz = spheres[:, [0, 2]] * 1e3
    r = radii * 1e3
    height = float((xz[:, 1] + r).max())
    span = min(float(np.abs(xz[:, 0]).max() + r.max()), max(60.0, 6 * height))
    return span, height


def view_coordinates(spheres: np.ndarray, azimuth_deg: float) -> np.ndarray:
    """Sphere centres in the frame of a side view taken from azimuth ``azimuth_deg`` (0 = the camera on the -y
    axis): x becomes the image's horizontal axis, y its depth, z stays up."""
    a = math.radians(azimuth_deg)
    ca, sa = math.cos(a), math.sin(a)
    x, y = spheres[:, 0], spheres[:, 1]
    return np.column_stack([x * ca + y * sa, -x * sa + y * ca, spheres[:, 2]])


def camera_side_view(c, beans, floor, spheres, radii, px_per_mm: float, azimuth_deg: float = 0.0) -> np.ndarray:
    """The heap as a camera level with the floor sees it, rendered by PyBullet's TinyRenderer (works in DIRECT
    mode): white beans, lit from the front, on a plain dark backdrop; 8-bit BGR.

    The camera stands 3 m away at ``azimuth_deg`` about the heap's axis (0: on the -y axis, looking along +y; the
    image's horizontal axis is then ``view_coordinates``' x) with a narrow field of view, so the projection is nearly orthographic (the
    heap's depth of +-0.1 m changes the scale by +-3 %, which leaves a straight flank straight). The floor and
    everything else is painted in the backdrop colour, as a photographer's backdrop and a level camera give.
    """
    backdrop = 0.12
    span, height = _frame(view_coordinates(spheres, azimuth_deg), radii)
    margin = 10.0
    w_mm, h_mm = 2 * (span + margin), height + 2 * margin
    width, heightpx = int(w_mm * px_per_mm), int(h_mm * px_per_mm)
    distance = 3.0
    centre_z = (height / 2) * 1e-3
    a = math.radians(azimuth_deg)
    view = c.computeViewMatrix([distance * math.sin(a), -distance * math.cos(a), centre_z], [0, 0, centre_z], [0, 0, 1])
    fov = 2 * math.degrees(math.atan(h_mm * 5e-4 / (distance - 0.0)))
    proj = c.computeProjectionMatrixFOV(fov=fov, aspect=w_mm / h_mm, nearVal=distance - 0.5, farVal=distance + 0.5)
    for b in beans:
        c.changeVisualShape(b, -1, rgbaColor=[0.93, 0.91, 0.86, 1.0])   # white kidney beans
    c.changeVisualShape(floor, -1, rgbaColor=[backdrop, backdrop, backdrop, 1.0])
    _, _, rgba, _, seg = c.getCameraImage(width, heightpx, view, proj, renderer=c.ER_TINY_RENDERER, shadow=0,
                                          lightDirection=[0.3, -1.0, 0.6])
    rgb = np.asarray(rgba, np.uint8).reshape(heightpx, width, 4)[:, :, :3]
    seg = np.asarray(seg).reshape(heightpx, width)
    bean_ids = np.array(beans)
    # The backdrop: every pixel that is not a bean (sky, floor, far floor edge) takes the backdrop colour.
    img = np.where(np.isin(seg, bean_ids)[:, :, None], rgb, np.uint8(backdrop * 255))
    return np.ascontiguousarray(img[:, :, ::-1])


def side_silhouette(spheres: np.ndarray, radii: np.ndarray, px_per_mm: float) -> np.ndarray:
    """Orthographic side view (x-z plane) of the spheres: dark heap on a white background, uint8 (H, W).

    Beans more than 3 heap-heights away from the heap's axis (runaways) are left out of the frame, as a
    photographer frames the heap."""
    import cv2
    xz = spheres[:, [0, 2]] * 1e3
    r = radii * 1e3
    span, height = _frame(spheres, radii)
    keep = np.abs(xz[:, 0]) < span
    margin = 10.0
    w = int(2 * (span + margin) * px_per_mm)
    h = int((height + 2 * margin) * px_per_mm)
    img = np.full((h, w), 255, np.uint8)
    for (x, z), rr in zip(xz[keep], r[keep]):
        cx = int(round((x + span + margin) * px_per_mm))
        cz = int(round((height + margin - z) * px_per_mm))
        cv2.circle(img, (cx, cz), max(1, int(round(rr * px_per_mm))), 40, -1)
    # The floor line: beans stand on z = 0.
    return img
