"""A small orthographic software rasterizer for ``render_mode="rgb_array"`` (numpy only).

It draws the arm as thick segments through the link-frame origins (forward kinematics of the
true joint angles, from the Rust core), the hammer handle and head, and the load-cell plate,
seen along the horizontal direction perpendicular to the base-to-load-cell line (the plane in
which joints 2 and 4 swing the hammer). Good enough for videos with Gymnasium's RecordVideo.
"""

from __future__ import annotations

from itertools import pairwise
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

__all__ = ["SceneRender", "draw_scene"]

WIDTH, HEIGHT = 320, 240
_BG = np.array([245, 245, 240], dtype=np.uint8)
_ARM = np.array([60, 90, 160], dtype=np.uint8)
_JOINT = np.array([30, 40, 60], dtype=np.uint8)
_HANDLE = np.array([150, 100, 50], dtype=np.uint8)
_HEAD = np.array([90, 90, 90], dtype=np.uint8)
_CELL = np.array([200, 60, 50], dtype=np.uint8)
_GROUND = np.array([170, 170, 160], dtype=np.uint8)

# The world window shown (m): horizontal along the view's x axis, and world z.
_X_RANGE = (-0.35, 1.05)
_Z_RANGE = (-0.1, 0.95)

_YS, _XS = np.mgrid[0:HEIGHT, 0:WIDTH].astype(np.float64)


def _to_pixels(p: npt.NDArray[np.float64], u: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """World points (n, 3) to pixel coordinates (n, 2): (column, row)."""
    sx = p @ u
    sz = p[:, 2]
    col = (sx - _X_RANGE[0]) / (_X_RANGE[1] - _X_RANGE[0]) * (WIDTH - 1)
    row = (_Z_RANGE[1] - sz) / (_Z_RANGE[1] - _Z_RANGE[0]) * (HEIGHT - 1)
    return np.stack([col, row], axis=1)


def _segment(
    img: npt.NDArray[np.uint8],
    a: npt.NDArray[np.float64],
    b: npt.NDArray[np.float64],
    radius: float,
    color: npt.NDArray[np.uint8],
) -> None:
    """Paints the pixels within `radius` of the segment a-b (pixel coordinates)."""
    d = b - a
    dd = float(d @ d)
    px, py = _XS - a[0], _YS - a[1]
    t = np.zeros_like(px) if dd == 0.0 else np.clip((px * d[0] + py * d[1]) / dd, 0.0, 1.0)
    ex, ey = px - t * d[0], py - t * d[1]
    img[ex * ex + ey * ey <= radius * radius] = color


def draw_scene(points: npt.NDArray[np.float64]) -> npt.NDArray[np.uint8]:
    """An RGB frame (HEIGHT, WIDTH, 3) uint8 of the core's ``render_points()`` (14, 3)."""
    base, links, flange = points[0], points[1:8], points[8]
    head, face = points[9], points[10]
    cell, normal_tip, half = points[11], points[12], points[13]
    horizontal = np.array([cell[0], cell[1], 0.0])
    norm = float(np.linalg.norm(horizontal))
    u = horizontal / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0])
    img = np.empty((HEIGHT, WIDTH, 3), dtype=np.uint8)
    img[:] = _BG
    ground = _to_pixels(np.array([[0.0, 0.0, 0.0]]), u)[0, 1]
    img[int(np.clip(ground, 0, HEIGHT - 1)) :, :] = _GROUND
    # The load-cell plate: its top surface across the view, with its thickness.
    normal = normal_tip - cell
    along = np.cross(normal, np.cross(u, normal))
    n_along = float(np.linalg.norm(along))
    along = along / n_along if n_along > 1e-9 else u
    top = np.array([cell - along * half[0], cell + along * half[0]])
    mid = top - normal * (0.5 * half[2])
    m = _to_pixels(mid, u)
    thick_px = max(2.0, 0.5 * half[2] / (_Z_RANGE[1] - _Z_RANGE[0]) * (HEIGHT - 1))
    _segment(img, m[0], m[1], thick_px, _CELL)
    post = _to_pixels(np.array([cell - normal * half[2], [cell[0], cell[1], 0.0]]), u)
    _segment(img, post[0], post[1], 2.0, _CELL)
    # The arm: base, link frames 1-7, flange.
    chain = _to_pixels(np.vstack([base, links, flange]), u)
    for a, b in pairwise(chain):
        _segment(img, a, b, 4.0, _ARM)
    for c in chain:
        _segment(img, c, c, 3.0, _JOINT)
    # The hammer: handle from the flange to the head, the head as a bar ending at the face.
    hp = _to_pixels(np.vstack([flange, head, face]), u)
    _segment(img, hp[0], hp[1], 1.5, _HANDLE)
    back = hp[1] + (hp[1] - hp[2])
    _segment(img, back, hp[2], 4.0, _HEAD)
    return img


class _Points(Protocol):
    def render_points(self) -> Any: ...


class _Rendered(Protocol):
    render_mode: str | None

    @property
    def _core(self) -> _Points: ...


class SceneRender:
    """The ``render`` of every environment: the arm over the episode's load cell, drawn from the
    Rust core's ``render_points()`` (``render_mode="rgb_array"``; None otherwise). A mixin
    listed before ``gymnasium.Env``."""

    def render(self: _Rendered) -> npt.NDArray[np.uint8] | None:
        """The arm at its true joint angles over the episode's load cell (rgb_array): the
        planned impact posture for the one-strike environments, the present tick's for the
        per-tick one."""
        if self.render_mode != "rgb_array":
            return None
        return draw_scene(np.asarray(self._core.render_points(), dtype=np.float64))
