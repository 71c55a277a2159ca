"""The things a ``SceneView`` draws besides the aircraft: radar and SAM zones, targets and
flocking rings, and the colours of the scene (team colours, threat colour map)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

RGB = tuple[float, float, float]

#: Team colours of the paper (Fig. 9): MAV yellow, UAVz1 blue, UAVzd1 orange, UAVz2 green,
#: UAVzd2 purple.
PAPER_COLOURS: dict[str, RGB] = {
    "MAV": (1.0, 0.84, 0.0),
    "UAVz1": (0.12, 0.35, 0.95),
    "UAVzd1": (1.0, 0.5, 0.05),
    "UAVz2": (0.1, 0.7, 0.2),
    "UAVzd2": (0.55, 0.2, 0.8),
}
#: Colours of other aircraft, in order of appearance.
PALETTE: tuple[RGB, ...] = (
    (0.0, 0.75, 0.8), (0.9, 0.2, 0.6), (0.55, 0.35, 0.15), (0.95, 0.95, 0.95),
    (0.5, 0.8, 0.1), (0.3, 0.3, 0.3), (0.6, 0.6, 1.0), (1.0, 0.6, 0.6))
#: Default exaggeration of the drawn aircraft, by airframe (MAV span 11 m -> 44 m, UAV span
#: 2.9 m -> 29 m), so that aircraft stay visible over a mission area of a few kilometres.
DEFAULT_SCALE: dict[str, float] = {"mav": 4.0, "uav_z": 10.0, "uav_zd": 10.0}
#: Threat colour map end points: yellow at threat 0, red at threat 1.
THREAT_LOW: RGB = (1.0, 0.9, 0.15)
THREAT_HIGH: RGB = (0.85, 0.05, 0.05)
RING_COLOUR: RGB = (0.55, 0.95, 1.0)
GROUND_COLOUR: RGB = (0.34, 0.43, 0.29)


@dataclass(frozen=True)
class Zone:
    """A radar or SAM zone on the ground.

    Attributes:
        x, y: centre (world frame, m).
        radius: radius on the ground (m): the radar's detection range or the SAM's kill zone.
        kind: ``"radar"`` (drawn as a dome with a mast) or ``"sam"`` (a flat-topped cylinder
            with a launcher).
        threat: threat level in [0, 1], the colour from yellow (0) to red (1).
        height: height of the volume (m); None: the radius for a radar dome (a hemisphere),
            half the radius for a SAM cylinder.
    """

    x: float
    y: float
    radius: float
    kind: Literal["radar", "sam"]
    threat: float = 0.5
    height: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("radar", "sam"):
            raise ValueError(f"zone kind must be 'radar' or 'sam', not {self.kind!r}")
        if not all(math.isfinite(v) for v in (self.x, self.y, self.radius)) or self.radius <= 0:
            raise ValueError(f"a zone needs a finite centre and a positive radius: {self}")
        _check_threat(self.threat)
        if self.height is not None and not (math.isfinite(self.height) and self.height > 0):
            raise ValueError(f"zone height must be positive (or None): {self.height!r}")

    @property
    def top(self) -> float:
        """Height of the drawn volume (m)."""
        if self.height is not None:
            return float(self.height)
        return float(self.radius if self.kind == "radar" else self.radius / 2)


@dataclass(frozen=True)
class Target:
    """A critical target on the ground, drawn as a diamond on a pole (a wreck once destroyed)."""

    x: float
    y: float
    name: str
    destroyed: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.x) and math.isfinite(self.y)):
            raise ValueError(f"a target needs a finite position: {self}")


@dataclass(frozen=True)
class Ring:
    """The flocking ring: the annulus [inner, outer] (m) around the named leader aircraft, drawn
    flat at the leader's altitude and following it."""

    leader: str
    inner: float
    outer: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.inner) and math.isfinite(self.outer)
                and 0 <= self.inner < self.outer):
            raise ValueError(f"a ring needs 0 <= inner < outer (m), got inner={self.inner!r}, "
                             f"outer={self.outer!r}")


def threat_colour(threat: float) -> RGB:
    """Colour of a threat level: yellow at 0 through orange to red at 1.

    Raises:
        ValueError: threat outside [0, 1] or not finite.
    """
    _check_threat(threat)
    return tuple(float(lo + (hi - lo) * threat)
                 for lo, hi in zip(THREAT_LOW, THREAT_HIGH))  # type: ignore[return-value]


def _check_threat(threat: float) -> None:
    if not (isinstance(threat, (int, float, np.floating)) and math.isfinite(threat)
            and 0.0 <= threat <= 1.0):
        raise ValueError(f"threat must be a number in [0, 1], got {threat!r}")


def _zone_opacity(zone_kind: str, threat: float) -> float:
    return (0.16 if zone_kind == "radar" else 0.22) + 0.3 * threat
