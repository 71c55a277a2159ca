"""Framing a scene: the camera meshcat looks through, aimed so that a set of points fills the
view, and the ground and grid laid under them."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hut_mj.viewer.meshes import _grid_object, _ground_object
from hut_mj.viewer.three import _ROOT, _matrix, _set_object, _set_property, _set_transform

_CAMERA_FOV = 50.0  # degrees, vertical
_CAMERA_DIRECTION = np.array([-0.25, -0.75, 1.05])  # from the scene centre, world frame
_CAMERA_ASPECT = 1.25  # width / height assumed when fitting the view (800 x 600 is 1.33)


def _view_axes() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit vectors towards the camera, to the screen's right and up (world frame)."""
    back = _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    return back, right, np.cross(back, right)


def _fit_view(points: np.ndarray, margin: float = 1.1) -> tuple[np.ndarray, float]:
    """Orbit centre (at the points' mean height) and camera distance along
    ``_CAMERA_DIRECTION`` at which ``points`` (M x 3) fill the view, centred: vertical field
    ``_CAMERA_FOV``, horizontal for a width / height of ``_CAMERA_ASPECT``."""
    back, right, up = _view_axes()
    ahead = np.array([-back[0], -back[1], 0.0]) / np.hypot(back[0], back[1])  # on the ground
    tan_v = math.tan(math.radians(_CAMERA_FOV) / 2)
    tan_h = tan_v * _CAMERA_ASPECT
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2
    for _ in range(4):  # fit, then move the centre to the middle of the projected extents
        rel = points - centre
        depth = rel @ back
        need = np.maximum(depth + np.abs(rel @ up) / tan_v, depth + np.abs(rel @ right) / tan_h)
        distance = margin * max(10.0, float(need.max()))
        z = distance - depth
        su, sv = (rel @ right) / z, (rel @ up) / z
        mid_u, mid_v = (su.max() + su.min()) / 2, (sv.max() + sv.min()) / 2
        centre = centre + right * (mid_u * distance) + ahead * (mid_v * distance / (ahead @ up))
    rel = points - centre
    depth = rel @ back
    need = np.maximum(depth + np.abs(rel @ up) / tan_v, depth + np.abs(rel @ right) / tan_h)
    return centre, margin * max(10.0, float(need.max()))


def _frame_commands(points: np.ndarray) -> list[dict[str, Any]]:
    """Camera aimed at the centre of ``points`` and far enough to see them all, ground and
    grid under them."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 30.0)
    centre, distance = _fit_view(points)
    offset = distance * _CAMERA_DIRECTION / np.linalg.norm(_CAMERA_DIRECTION)
    camera = "/Cameras/default/rotated/<object>"
    # meshcat's orbit controls always look at the browser's world origin, so the scene
    # (everything under /meshcat) is shifted to put its centre there; the camera lives in
    # meshcat's y-up frame "rotated" (Rx(90 deg) of the world)
    local = [float(offset[0]), float(offset[2]), float(-offset[1])]
    extent = max(6 * radius, 1000.0)
    out = [_set_transform(_ROOT, _matrix(translation=-centre)),
           _set_transform("/Cameras/default", np.eye(4)),
           _set_property(camera, "position", local),
           _set_property(camera, "fov", _CAMERA_FOV),
           _set_property(camera, "near", distance / 200),
           _set_property(camera, "far", distance + 8 * radius)]
    out.append(_set_object(f"{_ROOT}/ground", _ground_object(centre, extent)))
    out.append(_set_object(f"{_ROOT}/grid", _grid_object(centre, extent, radius)))
    return out
