"""What the operator sees: the state of the mission as the paper's display shows it (sec. 6.1,
Fig. 11): messages, elapsed time and goals, and per aircraft SAM- and radar-zone entries, height,
score and security state, with the 2D map of the threats.

The same :class:`Display` reaches every operator (simulated, scripted, or a person at the
console) with the messages of the decision; operators answer with ``planner.arbiter.Command``
objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hut_mj import situation
from planner.arbiter import Proposal


@dataclass(frozen=True)
class AircraftView:
    """One aircraft on the display.

    Attributes:
        name: ``MAV``, ``UAVz1``, ...
        kind: ``MAV``, ``UAV_Z`` or ``UAV_ZD``.
        x, y, altitude: Position, m.
        course: rad, counter-clockwise from east.
        airspeed: m/s.
        alive: Not lost.
        missiles: Missiles left.
        link: Data link up.
        max_speed: m/s (lower after damage).
        security: Security-state evaluation, 0 (in mortal danger) to 100 (safe)
            (``hut_mj.mission.security``).
        radar_entries, sam_entries: Zone entries so far.
        doing: What it is doing (an action's label, a command, or ``None`` when idle).
        place: The place it was last at (``Base``, ``TL1``, ...).
    """

    name: str
    kind: str
    x: float
    y: float
    altitude: float
    course: float
    airspeed: float
    alive: bool
    missiles: int
    link: bool
    max_speed: float
    security: float
    radar_entries: int
    sam_entries: int
    doing: str | None
    place: str


@dataclass(frozen=True)
class TargetView:
    """A critical target: name, position (m), whether it still stands, hits taken."""

    name: str
    x: float
    y: float
    alive: bool
    hits: int


@dataclass(frozen=True)
class Display:
    """The mission as the operator's display shows it at one decision.

    Attributes:
        time: Mission time, s.
        mode: ``autonomous``, ``following`` or ``mixed``.
        aircraft: Every aircraft, in team order.
        targets: The critical targets.
        threats: The living threat units of the 2D map (SAM sites and radars the team has seen,
            pop-ups included once they appear).
        task_locations: (4, 2) m.
        stations: Where each task location is worked from (place name -> (x, y) m).
        pending: Proposals waiting for the operator (mixed: their veto windows open; following:
            launches awaiting authorisation).
        plan: Per aircraft, the labels of its planned actions still to come, in order.
        goals: Targets destroyed so far.
    """

    time: float
    mode: str
    aircraft: tuple[AircraftView, ...]
    targets: tuple[TargetView, ...]
    threats: situation.Units
    task_locations: np.ndarray
    stations: dict[str, tuple[float, float]]
    pending: tuple[Proposal, ...] = ()
    plan: dict[str, tuple[str, ...]] = field(default_factory=dict)
    goals: int = 0

    def aircraft_named(self, name: str) -> AircraftView:
        """The aircraft called ``name``.

        Raises:
            KeyError: no such aircraft (the message lists them).
        """
        for view in self.aircraft:
            if view.name == name:
                return view
        raise KeyError(f"no aircraft {name!r} on the display; aircraft: {', '.join(a.name for a in self.aircraft)}")
