"""Mission scenarios as files: what ``mission/hut`` flies, written down (TOML, version 1).

A :class:`Scenario` is everything a mission's world holds at its start: the base, the task
locations, the critical targets (and decoys), the SAM sites and radar stations with their
ranges, the pop-up SAM schedule, the team (aircraft by airframe, formations, loadouts, start
positions), wind and turbulence, the time limit and the scripted events. The seeded generator
of ``mission/hut`` draws one (:func:`generate`); :func:`write_scenario` writes it,
:func:`load_scenario` reads it back (``tomllib``, validated by these pydantic models), and
``Mission(scenario=...)`` flies it. The format is documented in docs/scenarios.md.

Round trip: the seeded mission of seed S and the file ``generate(S)`` writes, flown with seed S,
are the same mission bit for bit. Floats are written with Python's ``repr`` (the shortest text
that reads back as the same double), headings in radians, and a scenario's dice (hits,
shoot-downs, random events) are those of its seed: flying a scenario, the task still makes the
seeded generator's draws from the episode's random state and then sets the file's world in
place of the drawn one, so the dice that follow are seed S's.

Errors name the key, the line and the fix (:class:`ScenarioError`): an unknown airframe, a site
outside the map, a formation without a scout, more missiles than hardpoints, an event naming an
aircraft the team does not have, ...

Naming (``hut_mj.suite.mission_view.Layout``): task locations ``TL1``.. in file order (area
``A<k>`` each), critical targets ``CT1``.. in file order, SAM sites ``SAM1``.. in file order and
the pop-up slots after them, radar stations ``radar1``...
"""

from __future__ import annotations

import functools
import math
import os
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from hut_mj.suite import threats
from hut_mj.suite.events import (
    POPUP_RADAR_RANGE,
    CommFailure,
    Damage,
    Event,
    Loss,
    PopUpSAM,
    events_from_dicts,
    events_to_dicts,
)
from hut_mj.suite.mission_view import POPUP_SLOTS, Layout

#: The format's version (``version = 1`` in every file).
VERSION = 1
#: The airframes a team may fly.
AIRFRAMES = ("mav", "uav_z", "uav_zd")
#: [design] The speed each airframe flies the mission at, m/s: the UAVs near their cruise, inside
#: both Aerosonde bands (20-30, 22-30 m/s); the MAV near the bottom of its band (36-70 m/s at
#: 500 m: 1.2 x the Cessna's stall speed), to stay with the team. No speed lies in every band
#: (the Aerosondes' top speed is below the Cessna's lowest safe one), so formations are UAV pairs.
#: A scenario's aircraft start at it unless the file gives a speed.
TRANSIT_SPEED = {"mav": 40.0, "uav_z": 26.0, "uav_zd": 26.0}
#: The seeded scenarios' start altitudes, m (MAV, UAVz1, UAVzd1, UAVz2, UAVzd2): different, so
#: collision-free.
BASE_ALTITUDE = (600.0, 560.0, 580.0, 520.0, 540.0)
#: The seeded scenarios' start formation: across and back of the MAV, m.
START_SIDE = (0.0, 150.0, 250.0, -150.0, -250.0)
START_BACK = (0.0, -100.0, -150.0, -100.0, -150.0)
#: The autopilot's altitude band, m (the mission's action bounds).
ALTITUDE_BAND = (100.0, 3000.0)
#: A radar station's range the file may give, m.
RADAR_STATION_RANGE = (100.0, 5000.0)
#: [design] Wind a scenario may blow, m/s per component (below every airframe's minimum speed).
MAX_WIND = 15.0


class ScenarioError(ValueError):
    """A scenario that cannot be flown: the message names the file, the line, the key and the fix."""


@functools.lru_cache(maxsize=None)
def envelope(airframe: str):
    """The operating envelope (speed band, hardpoints) of ``airframe``."""
    import hut_mj

    return hut_mj.find_aircraft(hut_mj.load_airframe(airframe)).envelope


# ---------------------------------------------------------------------------------- the schema


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Origin(_Model):
    """The geodetic point of the map's origin (Tacview's reference point), degrees and m."""

    latitude: float = Field(0.0, ge=-89.0, le=89.0)
    longitude: float = Field(0.0, ge=-180.0, le=180.0)
    altitude: float = 0.0


class MapBox(_Model):
    """The map: every site and start position lies inside, m (x east, y north)."""

    x: tuple[float, float] = (-20_000.0, 20_000.0)
    y: tuple[float, float] = (-20_000.0, 20_000.0)

    def contains(self, x: float, y: float) -> bool:
        return self.x[0] <= x <= self.x[1] and self.y[0] <= y <= self.y[1]

    def describe(self) -> str:
        return f"x in [{self.x[0]:g}, {self.x[1]:g}] m, y in [{self.y[0]:g}, {self.y[1]:g}] m"


class Point(_Model):
    x: float
    y: float


class Wind(_Model):
    """A steady wind, m/s (the MuJoCo model's ``opt.wind``: the air moves toward east, north, up)."""

    east: float = Field(0.0, ge=-MAX_WIND, le=MAX_WIND)
    north: float = Field(0.0, ge=-MAX_WIND, le=MAX_WIND)
    up: float = Field(0.0, ge=-MAX_WIND, le=MAX_WIND)


class Turbulence(_Model):
    """hut.aero's gusts: a Gauss-Markov process per body axis (intensity m/s, length m); every
    aircraft gets its own stream, seeded ``seed + its index``."""

    sigma: float = Field(0.0, ge=0.0, le=10.0)
    length: float = Field(200.0, gt=0.0)
    seed: int = Field(0, ge=0, lt=2 ** 31)


class Location(_Model):
    """A task location (``TL<k>``, in enemy area ``A<k>``)."""

    x: float
    y: float


class Target(_Model):
    """A critical target, or a decoy (a target only its identification tells apart), on a task
    location (at its point unless ``x``, ``y`` are given)."""

    location: str
    x: float | None = None
    y: float | None = None
    decoy: bool = False


class SamSite(_Model):
    """A SAM site: kill radius ``threats.SAM_KILL_FRACTION`` and no-escape radius
    ``threats.SAM_NO_ESCAPE_FRACTION`` of its radar range; ``defends`` the task location whose
    station a suppression destroys it from."""

    x: float
    y: float
    radar_range: float = Field(ge=POPUP_RADAR_RANGE[0], le=POPUP_RADAR_RANGE[1])
    defends: str | None = None


class Radar(_Model):
    """A radar station (detection only)."""

    x: float
    y: float
    range: float = Field(ge=RADAR_STATION_RANGE[0], le=RADAR_STATION_RANGE[1])


class PopUp(_Model):
    """A pop-up SAM: active from ``time`` (the enemy attack)."""

    time: float = Field(ge=0.0)
    x: float
    y: float
    radar_range: float = Field(ge=POPUP_RADAR_RANGE[0], le=POPUP_RADAR_RANGE[1])


class Aircraft(_Model):
    """One aircraft of the team: its airframe, formation, loadout and start state."""

    name: str = Field(min_length=1, pattern=r"^[A-Za-z][A-Za-z0-9_]*$")
    airframe: str
    formation: str | None = None
    missiles: int | None = Field(None, ge=0)
    x: float
    y: float
    altitude: float = Field(ge=ALTITUDE_BAND[0], le=ALTITUDE_BAND[1])
    heading: float | None = None
    heading_deg: float | None = None
    speed: float | None = Field(None, gt=0.0, le=100.0)

    @model_validator(mode="after")
    def _one_heading(self) -> Aircraft:
        if (self.heading is None) == (self.heading_deg is None):
            raise ValueError("give the start heading once: heading (rad) or heading_deg (degrees), counter-clockwise "
                             "from east")
        return self

    @property
    def heading_rad(self) -> float:
        return self.heading if self.heading is not None else math.radians(self.heading_deg)


class EventEntry(_Model):
    """A scripted event (``hut_mj.suite.events``): ``comm_failure``, ``damage`` or ``loss``."""

    kind: Literal["comm_failure", "damage", "loss"]
    time: float = Field(ge=0.0)
    aircraft: str
    duration: float | None = None
    speed_factor: float | None = None
    weapons_lost: int | None = None


class Scenario(_Model):
    """A mission scenario (module docstring; the format in docs/scenarios.md).

    Attributes:
        version: The format's version (1).
        name, description: For people.
        seed: The seed of the mission's dice (hits, shoot-downs, random events) when it is flown
            without one.
        time_limit: The mission's time limit, s.
        origin: The map origin's geodetic point (Tacview export).
        map: The map's extent.
        base: The team's base.
        wind, turbulence: The air.
        location, target, sam, radar, popup: The world, in name order.
        aircraft: The team, in team order.
        event: Scripted events.
    """

    version: int = VERSION
    name: str = ""
    description: str = ""
    seed: int = Field(0, ge=0, lt=2 ** 32)
    time_limit: float = Field(600.0, gt=0.0, le=3600.0)
    origin: Origin = Origin()
    map: MapBox = MapBox()
    base: Point = Point(x=0.0, y=0.0)
    wind: Wind = Wind()
    turbulence: Turbulence = Turbulence()
    location: tuple[Location, ...] = Field(min_length=1)
    target: tuple[Target, ...] = Field(min_length=1)
    sam: tuple[SamSite, ...] = ()
    radar: tuple[Radar, ...] = ()
    popup: tuple[PopUp, ...] = ()
    aircraft: tuple[Aircraft, ...] = Field(min_length=1)
    event: tuple[EventEntry, ...] = ()

    # ------------------------------------------------------------------ what the mission reads

    @property
    def place_names(self) -> tuple[str, ...]:
        return tuple(f"TL{k + 1}" for k in range(len(self.location)))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.aircraft)

    def layout(self) -> Layout:
        """The observation's rows (``hut_mj.suite.mission_view.Layout``)."""
        return _layout(self)

    def target_xy(self, k: int) -> tuple[float, float]:
        """Where target ``k`` (0-based) is: its own point or its task location's."""
        target = self.target[k]
        place = self.location[self.place_names.index(target.location)]
        return (place.x if target.x is None else target.x, place.y if target.y is None else target.y)

    def loadout(self) -> tuple[int, ...]:
        """Missiles each aircraft carries at the start (its hardpoints unless the file says less)."""
        return tuple(envelope(a.airframe).missiles if a.missiles is None else a.missiles for a in self.aircraft)

    @staticmethod
    def start_speed(aircraft: Aircraft) -> float:
        """An aircraft's start speed, m/s: the file's, or its airframe's ``TRANSIT_SPEED``."""
        return TRANSIT_SPEED[aircraft.airframe] if aircraft.speed is None else aircraft.speed

    def altitudes(self) -> tuple[float, ...]:
        """Each aircraft's start altitude, m: the one it keeps in a mission (collision-free)."""
        return tuple(a.altitude for a in self.aircraft)

    def popup_events(self) -> tuple[PopUpSAM, ...]:
        return tuple(PopUpSAM(p.time, p.x, p.y, p.radar_range) for p in self.popup)

    def events(self) -> tuple[Event, ...]:
        """The scripted events and the pop-ups, as ``hut_mj.suite.events`` objects, in file order."""
        entries = [{k: v for k, v in e.model_dump().items() if v is not None} for e in self.event]
        return self.popup_events() + events_from_dicts(entries, source="scenario", aircraft=self.names)

    def with_events(self, events: Sequence[Event]) -> Scenario:
        """This scenario with ``events`` added (pop-ups to ``popup``, the others to ``event``)."""
        popups = tuple(PopUp(time=e.time, x=e.x, y=e.y, radar_range=e.radar_range)
                       for e in events if isinstance(e, PopUpSAM))
        others = tuple(EventEntry(**d) for d in events_to_dicts(e for e in events if not isinstance(e, PopUpSAM)))
        return self.model_copy(update={"popup": self.popup + popups, "event": self.event + others})

    # ------------------------------------------------------------------ the checks of the format

    @model_validator(mode="after")
    def _check(self) -> Scenario:
        _check_world(self)
        return self


class _Problem(Exception):
    """One semantic problem: where (a key path) and what (the message with its fix). Not a
    ``ValueError``, so pydantic lets it through with its key path; :func:`parse_scenario` turns it
    into a :class:`ScenarioError` with the line."""

    def __init__(self, loc: tuple, message: str):
        super().__init__(message)
        self.loc = loc

    def __str__(self) -> str:
        return f"{_key(self.loc)}: {self.args[0]}"


def _check_world(s: Scenario) -> None:
    if s.version != VERSION:
        raise _Problem(("version",), f"version {s.version} is not a version this hut reads; write version = {VERSION}")
    for name in ("x", "y"):
        low, high = getattr(s.map, name)
        if not low < high:
            raise _Problem(("map", name), f"the map's {name} range [{low:g}, {high:g}] is empty; give [min, max] "
                           "with min < max")
    inside = s.map.describe()
    places = s.place_names

    def on_map(loc: tuple, x: float, y: float, what: str) -> None:
        if not s.map.contains(x, y):
            raise _Problem(loc, f"{what} at ({x:g}, {y:g}) m is outside the map ({inside}); move it inside "
                           "or widen [map]")

    on_map(("base",), s.base.x, s.base.y, "the base")
    for k, place in enumerate(s.location):
        on_map(("location", k), place.x, place.y, f"task location {places[k]}")
    for k, target in enumerate(s.target):
        if target.location not in places:
            raise _Problem(("target", k, "location"), f"target {k + 1} is on {target.location!r}, which is not a task "
                           f"location; choose one of {', '.join(places)}")
        if (target.x is None) != (target.y is None):
            raise _Problem(("target", k), "give both x and y of a target, or neither (it then sits on its task "
                           "location)")
        on_map(("target", k), *s.target_xy(k), f"target CT{k + 1}")
    if all(t.decoy for t in s.target):
        raise _Problem(("target",), "every target is a decoy; make at least one a critical target (decoy = false)")
    defended: dict[str, int] = {}
    for k, sam in enumerate(s.sam):
        on_map(("sam", k), sam.x, sam.y, f"SAM site SAM{k + 1}")
        if sam.defends is not None:
            if sam.defends not in places:
                raise _Problem(("sam", k, "defends"), f"SAM{k + 1} defends {sam.defends!r}, which is not a task "
                               f"location; choose one of {', '.join(places)} or leave defends out")
            if sam.defends in defended:
                raise _Problem(("sam", k, "defends"), f"SAM{k + 1} and SAM{defended[sam.defends] + 1} both defend "
                               f"{sam.defends}; a task location is defended by at most one SAM site (leave defends "
                               "out of one)")
            defended[sam.defends] = k
    for k, radar in enumerate(s.radar):
        on_map(("radar", k), radar.x, radar.y, f"radar station radar{k + 1}")
    for k, popup in enumerate(s.popup):
        on_map(("popup", k), popup.x, popup.y, f"pop-up SAM {k + 1}")
        if not popup.time < s.time_limit:
            raise _Problem(("popup", k, "time"), f"pop-up SAM {k + 1} at {popup.time:g} s is not inside the mission "
                           f"[0, {s.time_limit:g}) s; give a time below time_limit")
    _check_team(s)
    names = s.names
    for k, event in enumerate(s.event):
        if event.aircraft not in names:
            raise _Problem(("event", k, "aircraft"), f"event {k + 1} names aircraft {event.aircraft!r}, which the team "
                           f"does not have; choose one of {', '.join(names)}")
        if not event.time < s.time_limit:
            raise _Problem(("event", k, "time"), f"event {k + 1} at {event.time:g} s is not inside the mission "
                           f"[0, {s.time_limit:g}) s; give a time below time_limit")
        allowed = {"comm_failure": {"duration"}, "damage": {"speed_factor", "weapons_lost"}, "loss": set()}[event.kind]
        for key in ("duration", "speed_factor", "weapons_lost"):
            if getattr(event, key) is not None and key not in allowed:
                raise _Problem(("event", k, key), f"a {event.kind} event has no {key}; leave it out")
        if event.kind == "comm_failure" and event.duration is None:
            raise _Problem(("event", k), "a comm_failure event needs a duration (s); add duration = ...")
        try:
            events_from_dicts([{key: v for key, v in event.model_dump().items() if v is not None}],
                              source="scenario", aircraft=names)
        except ValueError as error:
            message = str(error).split(": ", 2)[-1]
            raise _Problem(("event", k), message) from None


def _check_team(s: Scenario) -> None:
    names = s.names
    seen: dict[str, int] = {}
    for i, a in enumerate(s.aircraft):
        if a.name in seen:
            raise _Problem(("aircraft", i, "name"), f"aircraft {i + 1} is called {a.name!r} like aircraft "
                           f"{seen[a.name] + 1}; give every aircraft its own name")
        seen[a.name] = i
        if a.airframe not in AIRFRAMES:
            raise _Problem(("aircraft", i, "airframe"), f"{a.name}: unknown airframe {a.airframe!r}; choose one of "
                           f"{', '.join(AIRFRAMES)}")
        band = envelope(a.airframe)
        if a.missiles is not None and a.missiles > band.missiles:
            raise _Problem(("aircraft", i, "missiles"), f"{a.name} carries {a.missiles} missiles but a {a.airframe} "
                           f"has {band.missiles} hardpoints; give missiles <= {band.missiles}")
        if not s.map.contains(a.x, a.y):
            raise _Problem(("aircraft", i), f"{a.name} starts at ({a.x:g}, {a.y:g}) m, outside the map "
                           f"({s.map.describe()}); move it inside or widen [map]")
        if a.formation is not None and a.airframe == "mav":
            raise _Problem(("aircraft", i, "formation"), f"{a.name} is a MAV in formation {a.formation!r}; a "
                           "formation is a uav_z scout and a uav_zd escort: leave the MAV's formation out")
    if not any(a.airframe == "mav" for a in s.aircraft):
        raise _Problem(("aircraft",), "the team has no MAV; add an aircraft with airframe = \"mav\" (the "
                       "commander: its operator confirms identifications)")
    formations: dict[str, list[int]] = {}
    for i, a in enumerate(s.aircraft):
        if a.formation is not None:
            formations.setdefault(a.formation, []).append(i)
    for formation, members in formations.items():
        airframes = [s.aircraft[i].airframe for i in members]
        where = ("aircraft", members[0], "formation")
        if "uav_z" not in airframes:
            raise _Problem(where, f"formation {formation!r} ({', '.join(names[i] for i in members)}) has no scout; a "
                           "formation is a uav_z scout and a uav_zd escort: add a uav_z to it")
        if airframes != ["uav_z", "uav_zd"]:
            raise _Problem(where, f"formation {formation!r} is {', '.join(f'{names[i]} ({f})' for i, f in zip(members, airframes))}; "
                           "a formation is a uav_z scout listed first and then its uav_zd escort")


def _layout(s: Scenario) -> Layout:
    places = s.place_names
    return Layout(aircraft=tuple((a.name, a.airframe, a.formation) for a in s.aircraft),
                  locations=len(s.location), targets=len(s.target), sams=len(s.sam), radars=len(s.radar),
                  popups=max(POPUP_SLOTS, len(s.popup) + 1),
                  defends=tuple(None if m.defends is None else places.index(m.defends) for m in s.sam),
                  base=(s.base.x, s.base.y), decoys=tuple(t.decoy for t in s.target),
                  target_at=tuple(places.index(t.location) for t in s.target))


# ---------------------------------------------------------------------------------- the seeded generator


def generate(random: np.random.RandomState | int, name: str | None = None, formations: int = 2) -> Scenario:
    """The seeded scenario of ``mission/hut``: its draws from ``random``, in the suite's order.

    The enemy zone lies in a random direction: 4 task locations 5-9 km from the base, 0.5 rad
    apart (+- 0.1); 2 critical targets at 2 of them; at every task location a SAM site (radar
    range ``threats.SAM_RANGE``, defending it) and a radar station (``threats.RADAR_RANGE``),
    each 400-1200 m from it in a random direction; the team of five at the base in two
    formations either side of the MAV, flying toward the enemy zone, each at its airframe's
    ``TRANSIT_SPEED``.

    Args:
        random: The episode's random state (advanced by the draws) or a seed.
        name: The scenario's name (default ``seed S`` for an int seed).
        formations: The team's formations (a ``uav_z`` scout and a ``uav_zd`` escort each)
            beside its one MAV: 2 is the seeded team; others change only the team (the enemy's
            draws are the same): formation k (``UAVz{k}``, ``UAVzd{k}``, ``Formation{k}``)
            starts on alternate sides of the MAV, 250 m further out every second formation,
            40 m lower than formation k - 1 (every aircraft at its own altitude).

    Returns:
        The scenario (its ``seed`` the int given, else 0).

    Raises:
        ValueError: ``formations`` not an integer in 1 ... ``MAX_FORMATIONS``.
    """
    if isinstance(formations, bool) or not isinstance(formations, (int, np.integer)) \
            or not 1 <= formations <= MAX_FORMATIONS:
        raise ValueError(f"formations must be an integer from 1 to {MAX_FORMATIONS}, got {formations!r}")
    seed = int(random) if isinstance(random, (int, np.integer)) else 0
    if isinstance(random, (int, np.integer)):
        random = np.random.RandomState(int(random))
    heading = random.uniform(-math.pi, math.pi)  # direction of the enemy zone
    locations = []
    for area in range(4):
        angle = heading + (area - 1.5) * 0.5 + random.uniform(-0.1, 0.1)
        locations.append(random.uniform(5000, 9000) * np.array([math.cos(angle), math.sin(angle)]))
    targets = random.choice(4, 2, replace=False)
    sam_xy, radar_xy = [], []
    for area in range(4):  # a SAM and a radar defend each task location
        for store in (sam_xy, radar_xy):
            angle = random.uniform(-math.pi, math.pi)
            offset = random.uniform(400, 1200) * np.array([math.cos(angle), math.sin(angle)])
            store.append(locations[area] + offset)
    sam_range = [random.uniform(*threats.SAM_RANGE) for _ in range(4)]
    radar_range = [random.uniform(*threats.RADAR_RANGE) for _ in range(4)]
    c, s = math.cos(heading), math.sin(heading)
    team = []
    for member, airframe, formation, side, back, altitude in _team(int(formations)):
        team.append(Aircraft(name=member, airframe=airframe, formation=formation, x=back * c - side * s,
                             y=back * s + side * c, altitude=altitude, heading=heading))
    return Scenario(
        name=f"seed {seed}" if name is None else name,
        description="the seeded scenario of mission/hut (hut scenario new --seed S)", seed=seed,
        location=tuple(Location(x=float(p[0]), y=float(p[1])) for p in locations),
        target=tuple(Target(location=f"TL{t + 1}") for t in targets),
        sam=tuple(SamSite(x=float(p[0]), y=float(p[1]), radar_range=float(r), defends=f"TL{k + 1}")
                  for k, (p, r) in enumerate(zip(sam_xy, sam_range))),
        radar=tuple(Radar(x=float(p[0]), y=float(p[1]), range=float(r)) for p, r in zip(radar_xy, radar_range)),
        aircraft=tuple(team))


_DEFAULT_TEAM = (("MAV", "mav", None), ("UAVz1", "uav_z", "Formation1"), ("UAVzd1", "uav_zd", "Formation1"),
                 ("UAVz2", "uav_z", "Formation2"), ("UAVzd2", "uav_zd", "Formation2"))
#: The most formations :func:`generate` places (the lowest then flies at 280 m, inside the
#: autopilot's band).
MAX_FORMATIONS = 8


def _team(formations: int) -> list[tuple[str, str, str | None, float, float, float]]:
    """(name, airframe, formation, side, back, altitude) per aircraft of a team of ``formations``
    (:func:`generate`); formations 1 and 2 are the seeded team's."""
    out = [(*_DEFAULT_TEAM[0], START_SIDE[0], START_BACK[0], BASE_ALTITUDE[0])]
    for k in range(1, formations + 1):
        if k <= 2:
            out += [(*_DEFAULT_TEAM[i], START_SIDE[i], START_BACK[i], BASE_ALTITUDE[i]) for i in (2 * k - 1, 2 * k)]
            continue
        sign, out_by, drop = (1.0 if k % 2 else -1.0), 250.0 * ((k - 1) // 2), 40.0 * (k - 1)
        out += [(f"UAVz{k}", "uav_z", f"Formation{k}", sign * (START_SIDE[1] + out_by), START_BACK[1],
                 BASE_ALTITUDE[1] - drop),
                (f"UAVzd{k}", "uav_zd", f"Formation{k}", sign * (START_SIDE[2] + out_by), START_BACK[2],
                 BASE_ALTITUDE[2] - drop)]
    return out


def package_name(name: str, package: int) -> str:
    """An aircraft's or formation's name in package ``package`` (0-based) of a larger team, as the
    planner names them: ``MAV`` -> ``MAV2``, ``UAVzd1`` -> ``UAVzd3``, ``Formation2`` ->
    ``Formation4`` in package 1; a name without a number gets the package's (``Eagle`` ->
    ``Eagle2``)."""
    if package == 0:
        return name
    stem = name.rstrip("0123456789")
    if name == "MAV" or stem == name:
        return f"{name}{package + 1}"
    return f"{stem}{int(name[len(stem):]) + 2 * package}"


def tile(scenario: Scenario, packages: int, spacing: float = 20_000.0) -> Scenario:
    """``packages`` copies of a scenario side by side: a larger team, each package with its own
    copy of the world, shifted by ``(p - (packages - 1) / 2) * spacing`` across the direction of
    the task locations' centre (as ``hut_mj.mission.world.build_world(packages=...)`` tiles the
    planner's world), sharing one base; the map widened to hold them.

    Args:
        scenario: The package's scenario (its team: a MAV and two formations, or any).
        packages: How many (>= 1).
        spacing: Distance between packages, m.

    Returns:
        The tiled scenario: aircraft, formations, locations, targets and sites renamed as the
        planner names larger teams (``MAV2``, ``UAVz3``, ``TL5``, ``CT3``, ``SAM5``, ...).

    Raises:
        ValueError: ``packages`` below 1.
    """
    if int(packages) != packages or packages < 1:
        raise ValueError(f"packages must be an integer >= 1, got {packages!r}")
    if packages == 1:
        return scenario
    centre = np.mean([[p.x, p.y] for p in scenario.location], axis=0)
    across = np.array([-centre[1], centre[0]]) / max(float(np.linalg.norm(centre)), 1e-9)
    shifts = [(p - (packages - 1) / 2.0) * spacing * across for p in range(packages)]
    n = len(scenario.location)

    def moved(item, shift):
        return item.model_copy(update={"x": item.x + float(shift[0]), "y": item.y + float(shift[1])})

    def place(name: str | None, p: int) -> str | None:
        return None if name is None else f"TL{int(name[2:]) + p * n}"

    location, target, sam, radar, popup, aircraft, event = [], [], [], [], [], [], []
    for p, shift in enumerate(shifts):
        location += [moved(x, shift) for x in scenario.location]
        for t in scenario.target:
            update = {"location": place(t.location, p)}
            if t.x is not None:
                update.update(x=t.x + float(shift[0]), y=t.y + float(shift[1]))
            target.append(t.model_copy(update=update))
        sam += [moved(m, shift).model_copy(update={"defends": place(m.defends, p)}) for m in scenario.sam]
        radar += [moved(r, shift) for r in scenario.radar]
        popup += [moved(u, shift) for u in scenario.popup]
        for a in scenario.aircraft:
            aircraft.append(moved(a, shift).model_copy(update={
                "name": package_name(a.name, p),
                "formation": None if a.formation is None else package_name(a.formation, p)}))
        event += [e.model_copy(update={"aircraft": package_name(e.aircraft, p)}) for e in scenario.event]
    xs = [x for box in ([p.x for p in location], [a.x for a in aircraft]) for x in box]
    ys = [y for box in ([p.y for p in location], [a.y for a in aircraft]) for y in box]
    margin = 5_000.0
    box = MapBox(x=(min(scenario.map.x[0], min(xs) - margin), max(scenario.map.x[1], max(xs) + margin)),
                 y=(min(scenario.map.y[0], min(ys) - margin), max(scenario.map.y[1], max(ys) + margin)))
    return Scenario.model_validate({
        **{k: getattr(scenario, k) for k in ("version", "seed", "time_limit", "origin", "base", "wind",
                                             "turbulence")},
        "name": f"{scenario.name} x {packages} packages" if scenario.name else f"{packages} packages",
        "description": scenario.description, "map": box, "location": tuple(location), "target": tuple(target),
        "sam": tuple(sam), "radar": tuple(radar), "popup": tuple(popup), "aircraft": tuple(aircraft),
        "event": tuple(event)})


# ---------------------------------------------------------------------------------- files


def _line_index(text: str) -> dict[tuple, int]:
    """The line (1-based) of every table header and key of a TOML text, by key path: ``("map",)``,
    ``("aircraft", 2)``, ``("aircraft", 2, "airframe")``, ``("seed",)`` (arrays of tables and
    tables written as headers; inline tables by their key)."""
    index: dict[tuple, int] = {}
    counts: dict[str, int] = {}
    table: tuple = ()
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip() if not raw.lstrip().startswith(("\"", "'")) else raw.strip()
        if line.startswith("[["):
            name = line.strip("[] ").strip()
            k = counts.get(name, 0)
            counts[name] = k + 1
            table = (name, k)
            index.setdefault((name,), number)
            index[table] = number
        elif line.startswith("["):
            table = (line.strip("[] ").strip(),)
            index[table] = number
        elif "=" in line:
            key = line.split("=", 1)[0].strip().strip("\"'")
            index.setdefault(table + (key,), number)
    return index


def _locate(loc: tuple, lines: dict[tuple, int]) -> int | None:
    for end in range(len(loc), 0, -1):
        if loc[:end] in lines:
            return lines[loc[:end]]
    return None


def _key(loc: Sequence) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


_FIXES = {
    "extra_forbidden": "remove it or check its spelling (docs/scenarios.md lists the keys)",
    "missing": "add it (docs/scenarios.md lists the keys)",
}


def _from_pydantic(error: ValidationError, source: str, lines: dict[tuple, int]) -> ScenarioError:
    first = error.errors()[0]
    loc = tuple(part for part in first["loc"] if not (isinstance(part, str) and part.startswith("function-")))
    message = first["msg"]
    if first["type"] == "extra_forbidden":
        message = f"unknown key {loc[-1]!r}; {_FIXES['extra_forbidden']}"
    elif first["type"] == "missing":
        message = f"missing key {loc[-1]!r}; {_FIXES['missing']}"
    elif first["type"].startswith("value_error"):
        message = message.removeprefix("Value error, ")
    else:
        message = f"{message} (got {first.get('input')!r}); give a value of the right type and range"
    line = _locate(loc, lines)
    return ScenarioError(f"{source}:{line if line else '?'}: {_key(loc)}: {message}")


def parse_scenario(text: str, source: str = "scenario") -> Scenario:
    """A scenario from TOML text.

    Args:
        text: The file's text.
        source: What to call it in errors (the file's path).

    Raises:
        ScenarioError: malformed TOML (the parser's line) or a scenario that cannot be flown: the
            message names the source, the line, the key and the fix.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"{source}: malformed TOML: {error}; fix the syntax (docs/scenarios.md has an "
                            "example)") from None
    lines = _line_index(text)
    try:
        return Scenario.model_validate(data)
    except ValidationError as error:
        raise _from_pydantic(error, source, lines) from None
    except _Problem as problem:  # raised inside the model validator only when pydantic lets it through
        raise ScenarioError(f"{source}:{_locate(problem.loc, lines) or '?'}: {problem}") from None


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read and validate a scenario file (TOML, version 1; docs/scenarios.md).

    Raises:
        FileNotFoundError: no such file.
        ScenarioError: a bad file (the message names the file, the line, the key and the fix).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no scenario file {str(path)!r}; write one with `hut scenario new --out FILE.toml`")
    if path.suffix.lower() != ".toml":
        raise ScenarioError(f"scenario file {str(path)!r} must be TOML and end in .toml, got {path.suffix!r}")
    return parse_scenario(path.read_text(encoding="utf-8"), str(path))


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(float(value))
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} to TOML")


def _table(lines: list[str], header: str, model: BaseModel, comment: str = "") -> None:
    lines.append("")
    if comment:
        lines.append(f"# {comment}")
    lines.append(header)
    for key, value in model.model_dump(exclude_none=True).items():
        lines.append(f"{key} = {_value(value)}")


def scenario_text(scenario: Scenario) -> str:
    """The TOML text of a scenario (floats as ``repr``: it reads back exactly)."""
    s = scenario
    lines = ["# hut-mj mission scenario (docs/scenarios.md); read by `hut mission --scenario FILE`",
             f"version = {s.version}", f"name = {_value(s.name)}", f"description = {_value(s.description)}",
             "# the seed of the dice (hits, shoot-downs, random events) when flown without --seed",
             f"seed = {s.seed}", f"time_limit = {_value(s.time_limit)}  # s"]
    _table(lines, "[origin]", s.origin, "geodetic point of the map's origin (degrees, m): Tacview's reference")
    _table(lines, "[map]", s.map, "the map's extent, m (x east, y north): every site lies inside")
    _table(lines, "[base]", s.base, "the team's base, m")
    _table(lines, "[wind]", s.wind, "steady wind, m/s (the air moves toward east, north, up)")
    _table(lines, "[turbulence]", s.turbulence, "gusts: intensity sigma m/s, length m, seed (0 sigma: none)")
    names = s.place_names
    for k, item in enumerate(s.location):
        _table(lines, "[[location]]", item, f"{names[k]} (area A{k + 1})")
    for k, item in enumerate(s.target):
        _table(lines, "[[target]]", item, f"CT{k + 1}" + (" (a decoy)" if item.decoy else ""))
    for k, item in enumerate(s.sam):
        _table(lines, "[[sam]]", item, f"SAM{k + 1}: radar range m; kill radius {threats.SAM_KILL_FRACTION:g}, "
               f"no-escape radius {threats.SAM_NO_ESCAPE_FRACTION:g} of it")
    for k, item in enumerate(s.radar):
        _table(lines, "[[radar]]", item, f"radar{k + 1}: detection range m")
    for k, item in enumerate(s.popup):
        _table(lines, "[[popup]]", item, f"pop-up SAM {k + 1}: active from time s")
    for item in s.aircraft:
        _table(lines, "[[aircraft]]", item, f"{item.name}: heading rad counter-clockwise from east, altitude m, "
               "speed m/s")
    for item in s.event:
        _table(lines, "[[event]]", item)
    return "\n".join(lines) + "\n"


def write_scenario(scenario: Scenario, path: str | os.PathLike) -> Path:
    """Write a scenario file atomically (TOML; it reads back equal).

    Returns:
        The path.
    """
    from hut_mj.outputs import write_atomic

    return write_atomic(path, scenario_text(scenario))


def scenario_path(name: str) -> Path:
    """A shipped scenario (``models/scenarios/NAME.toml``; ``paper``: the paper's test scenario).

    Raises:
        ValueError: no shipped scenario of that name (the message lists them).
    """
    from importlib import resources

    folder = Path(str(resources.files("hut_mj.models").joinpath("scenarios")))
    path = folder / f"{name}.toml"
    if not path.is_file():
        shipped = sorted(p.stem for p in folder.glob("*.toml"))
        raise ValueError(f"no shipped scenario {name!r}; shipped: {', '.join(shipped)} (or give a FILE.toml)")
    return path


def resolve(spec: str | os.PathLike | Scenario) -> Scenario:
    """A scenario from a file path, a shipped name (``paper``), or a scenario.

    Raises:
        FileNotFoundError, ScenarioError, ValueError: as :func:`load_scenario`, :func:`scenario_path`.
    """
    if isinstance(spec, Scenario):
        return spec
    text = str(spec)
    if not text.endswith(".toml") and os.sep not in text and "/" not in text:
        return load_scenario(scenario_path(text))
    return load_scenario(text)
