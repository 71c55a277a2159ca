"""Situation assessment: threat levels of enemy units and the situation map (paper sec. 5.2).

Threat of one unit at distance D, with radar detection range RR (``radar_range``), missile
kill-zone radius RM (``kill_radius``) and no-escape radius RMk (``no_escape_radius``),
RMk <= RM <= RR:

    Tp(D) = 0                                              D >= RR    (undetected)
          = T_DETECT (RR - D) / (RR - RM)                  RM <= D < RR  (tracked, out of range)
          = T_DETECT + (1 - T_DETECT) (RM - D) / (RM - RMk) RMk <= D < RM (in the kill zone)
          = 1                                              D < RMk   (no escape)

[design] piecewise linear, continuous, with T_DETECT = 0.2 at the edge of the kill zone. A
radar station has no missiles: RM = RMk = 0, so its threat rises linearly to T_DETECT at the
station. Units combine as independent hits, Ts = 1 - prod_i (1 - Tp_i). The situation map is an
RGB image whose red channel is (Ts - Tmin) / (Tmax - Tmin) * (Cmax - Cmin) + Cmin with
Cmax = 255, Cmin = 0 (Tmin = 0, Tmax = 1); [design] green marks the aircraft and blue the
destination.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

T_DETECT = 0.2
C_MIN, C_MAX = 0.0, 255.0


@dataclass(frozen=True)
class Units:
    """K enemy units as arrays: positions (K, 2) m and radii (K,) m; ``sam`` marks units with
    missiles (the rest are radar stations)."""

    xy: np.ndarray
    radar_range: np.ndarray
    kill_radius: np.ndarray
    no_escape_radius: np.ndarray

    def __post_init__(self):
        for name in ("radar_range", "kill_radius", "no_escape_radius"):
            value = np.asarray(getattr(self, name), float)
            if value.shape != (len(self.xy),) or not np.isfinite(value).all() or (value < 0).any():
                raise ValueError(f"Units.{name} must be {len(self.xy)} finite radii >= 0")
        if ((self.no_escape_radius > self.kill_radius)
                | (self.kill_radius > self.radar_range)).any():
            raise ValueError("each unit needs no_escape_radius <= kill_radius <= radar_range")

    @property
    def sam(self) -> np.ndarray:
        return np.asarray(self.kill_radius) > 0

    def __len__(self) -> int:
        return len(self.xy)

    def subset(self, mask: np.ndarray) -> "Units":
        return Units(self.xy[mask], self.radar_range[mask], self.kill_radius[mask],
                     self.no_escape_radius[mask])


def threat_level(distance, radar_range, kill_radius, no_escape_radius) -> np.ndarray:
    """Tp(D) of one unit (see the module docstring), broadcast over all arguments."""
    d = np.asarray(distance, float)
    rr, rm, rk = (np.asarray(x, float) for x in (radar_range, kill_radius, no_escape_radius))
    tracked = T_DETECT * (rr - d) / np.maximum(rr - rm, 1e-9)
    kill = T_DETECT + (1 - T_DETECT) * (rm - d) / np.maximum(rm - rk, 1e-9)
    return np.where(d >= rr, 0.0, np.where(d >= rm, tracked, np.where(d >= rk, kill, 1.0)))


def unit_threats(points, units: Units) -> np.ndarray:
    """Tp of every unit at ``points`` (..., 2): (..., K)."""
    points = np.asarray(points, float)
    d = np.linalg.norm(points[..., None, :] - units.xy, axis=-1)  # (..., K)
    return threat_level(d, units.radar_range, units.kill_radius, units.no_escape_radius)


def combine(tp: np.ndarray) -> np.ndarray:
    """Ts of independent units' threats ``tp`` (..., K): 1 - prod over the last axis of (1 - Tp)."""
    return 1.0 - np.prod(1.0 - np.asarray(tp, float), axis=-1)


def combined_threat(points, units: Units) -> np.ndarray:
    """Ts at ``points`` (..., 2): 1 - prod over units of (1 - Tp)."""
    points = np.asarray(points, float)
    if len(units) == 0:
        return np.zeros(points.shape[:-1])
    return combine(unit_threats(points, units))


def in_zones(points, units: Units) -> tuple[np.ndarray, np.ndarray]:
    """(inside any radar detection range, inside any SAM kill zone) at ``points`` (..., 2)."""
    points = np.asarray(points, float)
    if len(units) == 0:
        empty = np.zeros(points.shape[:-1], bool)
        return empty, empty
    d = np.linalg.norm(points[..., None, :] - units.xy, axis=-1)
    return (d < units.radar_range).any(axis=-1), ((d < units.kill_radius) & units.sam).any(axis=-1)


@dataclass(frozen=True)
class MapFrame:
    """The square area a situation map shows: centre (m) and side length (m)."""

    centre: tuple[float, float]
    extent: float
    size: int = 84

    def pixel_centres(self) -> np.ndarray:
        """(size, size, 2) world (x, y) of every pixel; row 0 is the north (max y) edge."""
        half = self.extent / 2
        step = self.extent / self.size
        xs = self.centre[0] - half + step * (np.arange(self.size) + 0.5)
        ys = self.centre[1] + half - step * (np.arange(self.size) + 0.5)
        gx, gy = np.meshgrid(xs, ys)
        return np.stack([gx, gy], axis=-1)

    def pixel_of(self, xy) -> tuple[np.ndarray, np.ndarray]:
        """(row, column) of world points (..., 2), clipped to the map."""
        xy = np.asarray(xy, float)
        step = self.extent / self.size
        col = np.floor((xy[..., 0] - (self.centre[0] - self.extent / 2)) / step).astype(int)
        row = np.floor(((self.centre[1] + self.extent / 2) - xy[..., 1]) / step).astype(int)
        return np.clip(row, 0, self.size - 1), np.clip(col, 0, self.size - 1)


def threat_image(units: Units, frame: MapFrame, t_min: float = 0.0,
                 t_max: float = 1.0) -> np.ndarray:
    """The red channel (size, size) uint8 of the situation map."""
    ts = combined_threat(frame.pixel_centres(), units)
    scaled = (ts - t_min) / (t_max - t_min) * (C_MAX - C_MIN) + C_MIN
    return np.clip(np.rint(scaled), 0, 255).astype(np.uint8)


def situation_map(units: Units, frame: MapFrame, aircraft_xy=None, destination_xy=None,
                  threat: np.ndarray | None = None) -> np.ndarray:
    """RGB situation map (size, size, 3) uint8: red threat, green aircraft, blue destination.

    ``threat`` may pass a precomputed ``threat_image`` (it only changes with the units).
    """
    image = np.zeros((frame.size, frame.size, 3), np.uint8)
    image[..., 0] = threat_image(units, frame) if threat is None else threat
    for channel, xy in ((1, aircraft_xy), (2, destination_xy)):
        if xy is not None:
            row, col = frame.pixel_of(xy)
            r0, r1 = np.maximum(row - 1, 0), np.minimum(row + 2, frame.size)
            c0, c1 = np.maximum(col - 1, 0), np.minimum(col + 2, frame.size)
            image[r0:r1, c0:c1, channel] = 255
    return image
