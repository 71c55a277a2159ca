"""One world: the planner's HUT problem built from a mission-suite state.

The mission suite (``hut_mj.suite.mission``) draws the scenario and flies it; this module turns
what the team observes of it (the suite's observation) and what the runtime knows has been done
into a :class:`planner.hut.HUTWorld`, in metres and seconds:

* **Places**: ``Base`` (where the team starts, the origin), one *station* per task location
  (where aircraft search, identify, strike and assess it from; see :func:`stations`), and an
  ``At_<aircraft>`` place for each aircraft away from both (mid-mission replanning).
* **Threat**: the planner's exposures and site threats are integrals of ``hut_mj.situation``'s
  combined threat Ts of the units the team sees (targets excluded), the field the aircraft fly
  through and the D3QN path planner sees. The SAM site of area k (suite unit 2 + k) defends
  task location TL(k+1): a ``suppress`` from that station destroys it. Pop-up SAMs defend no
  place: the plan treats them as permanent.
* **Aircraft**: planning speed = the transit speed the executor flies (``TRANSIT_SPEED`` of
  its airframe), capped by the aircraft's current maximum (damage); missiles, link and losses
  as observed.
* **Targets**: ``CT1``/``CT2`` are suite units 0/1, each at the task location it sits on; a
  strike fires the hits it still needs (2 less the hits it took).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

import hut_mj
from hut_mj import geometry, situation
from hut_mj.suite import mission as mission_suite
from hut_mj.suite.scenario import package_name
from hut_mj.suite.mission_view import DEFAULT_LAYOUT, AircraftRows, Layout, MissionView, UnitRows
from planner.hut import AircraftSpec, HUTWorld, Place, TargetSpec, build_tables

BASE = "Base"
KIND_OF_AIRFRAME = {"mav": "MAV", "uav_z": "UAV_Z", "uav_zd": "UAV_ZD"}


def team_of(layout: Layout) -> tuple[tuple[str, str, str | None], ...]:
    """A layout's team as the planner sees it: (name, planner kind, formation) per aircraft."""
    return tuple((name, KIND_OF_AIRFRAME[airframe], formation) for name, airframe, formation in layout.aircraft)


#: The paper's team, (name, planner kind, formation): the default layout's.
TEAM = team_of(DEFAULT_LAYOUT)
#: The task locations (``TL1``..) and the critical targets (``CT1``, ``CT2``) by name (the
#: default layout's; a scenario's are ``layout.place_names`` and ``layout.target_names``).
PLACES: tuple[str, ...] = DEFAULT_LAYOUT.place_names
TARGETS: tuple[str, ...] = DEFAULT_LAYOUT.target_names
#: The formations of the team, by name (the default layout's).
FORMATIONS: tuple[str, ...] = DEFAULT_LAYOUT.formations
#: [design] Ground speed each airframe flies between places, m/s: the suite's
#: (``hut_mj.suite.mission.TRANSIT_SPEED``); a formation's two UAVs fly the same.
TRANSIT_SPEED = mission_suite.TRANSIT_SPEED
#: [design] Bank of the loiter orbit on station.
LOITER_BANK = math.radians(20.0)


def loiter_radius_of(airframe: str) -> float:
    """Radius of an airframe's loiter orbit on station, m: the turn radius of a 20 deg bank at
    its transit speed, v^2 / (g tan 20 deg)."""
    return float(geometry.turn_radius(TRANSIT_SPEED[airframe], LOITER_BANK))


def at_place_of(airframe: str) -> float:
    """Within this distance of a place's point, m, an aircraft of ``airframe`` counts as there:
    two of its loiter radii."""
    return 2.0 * loiter_radius_of(airframe)


#: The widest loiter orbit of the team (the MAV's), m: the circle a station is scored on.
LOITER_RADIUS = max(loiter_radius_of(airframe) for _, airframe in hut_mj.TEAM)
#: [design] Farthest a station may be from its task location, m (the EO sensor's range).
STATION_RANGE = 1500.0


@dataclass(frozen=True)
class Progress:
    """What the team has done so far, as the runtime saw it happen.

    Attributes:
        searched: Task locations searched (``"TL1"``, ...).
        identified: Targets identified (``"CT1"``, ...).
        assessed: Targets assessed.
        planned: Whether the operator approved a plan already.
        decoys: Targets whose identification showed a decoy (nothing more to do there).

    An aircraft that has flown home is still airborne (the suite models no landing), so a
    replan may send it out again.
    """

    searched: frozenset[str] = frozenset()
    identified: frozenset[str] = frozenset()
    assessed: frozenset[str] = frozenset()
    planned: bool = False
    decoys: frozenset[str] = frozenset()


def threat_units(units_obs: np.ndarray) -> tuple[situation.Units, list[int]]:
    """The living threat units (SAMs, radars) of a ``units`` observation and their rows."""
    return (mission_suite.units_from_observation(units_obs),
            [int(r) for r in mission_suite.unit_rows(units_obs)])


def _ring(centre: np.ndarray, radius: float, count: int = 24) -> np.ndarray:
    angles = np.linspace(0.0, 2 * math.pi, count, endpoint=False)
    return centre + radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def stations(task_locations: np.ndarray, units: situation.Units) -> np.ndarray:
    """The station of every task location: the centre of the loiter orbit it is worked from.

    [design] Candidates lie on rings of 0-``STATION_RANGE`` m (every 150 m, 24 bearings) around
    the task location; each is scored on the team's widest loiter circle (``LOITER_RADIUS``,
    the MAV's): 10 x the mean
    Ts of the SAM sites (what shoots) + the mean Ts of every unit (radar detection) + 0.05 per
    km from the task location (closer gives better shots). The least score wins (ties: the
    first candidate, so the choice is deterministic).

    Args:
        task_locations: (L, 2) m.
        units: The threat units (``threat_units``).

    Returns:
        (L, 2) station centres, m.
    """
    sams = units.subset(units.sam)
    radii = np.arange(0.0, STATION_RANGE + 1.0, 150.0)
    bearings = np.linspace(0.0, 2 * math.pi, 24, endpoint=False)
    offsets = np.concatenate([[[0.0, 0.0]]] + [r * np.stack([np.cos(bearings), np.sin(bearings)], -1)
                                               for r in radii[1:]])
    circle = _ring(np.zeros(2), LOITER_RADIUS)
    out = []
    for location in np.asarray(task_locations, float):
        candidates = location + offsets                        # (C, 2)
        orbit = candidates[:, None, :] + circle[None]          # (C, 24, 2)
        score = (10.0 * situation.combined_threat(orbit, sams).mean(axis=1)
                 + situation.combined_threat(orbit, units).mean(axis=1)
                 + 0.05 * np.linalg.norm(offsets, axis=1) / 1000.0)
        out.append(candidates[int(np.argmin(score))])
    return np.array(out)


@dataclass(frozen=True)
class MissionSnapshot:
    """A mission-suite state as the team knows it.

    Attributes:
        time: Mission time, s.
        aircraft: The observation's ``aircraft`` rows (x, y, altitude, course, airspeed, roll,
            alive, missiles, Ts).
        units: The observation's ``units`` rows.
        task_locations: (4, 2) m.
        comm: Per aircraft: data link up.
        speed_max: Per aircraft: maximum speed now, m/s.
        at: Per aircraft: the place it is on (name), or ``None`` when it is between places.
        progress: What has been done.
        station_xy: The stations (default: computed from the units with :func:`stations`).
        layout: What the rows are (the scenario's; default the seeded scenarios').
    """

    time: float
    aircraft: np.ndarray
    units: np.ndarray
    task_locations: np.ndarray
    comm: tuple[bool, ...]
    speed_max: tuple[float, ...]
    at: Mapping[str, str | None] = field(default_factory=dict)
    progress: Progress = field(default_factory=Progress)
    station_xy: np.ndarray | None = None
    layout: Layout = DEFAULT_LAYOUT

    @classmethod
    def from_observation(cls, observation: Mapping[str, np.ndarray], time: float,
                         at: Mapping[str, str | None] | None = None, progress: Progress | None = None,
                         station_xy: np.ndarray | None = None) -> "MissionSnapshot":
        """The snapshot of one copy's mission observation (a mapping of arrays or a
        ``MissionView``; ``status`` read when present)."""
        view = MissionView(observation)
        aircraft = np.asarray(view.aircraft.array, float)
        if view.status is not None:
            comm = tuple(bool(v) for v in view.status.link)
            speed_max = tuple(float(v) for v in view.status.max_speed)
        else:
            comm = (True,) * len(aircraft)
            speed_max = tuple(float(e.speed_max) for e in _envelopes(view.layout))
        return cls(float(time), aircraft, np.asarray(view.units.array, float),
                   np.asarray(view.task_locations, float), comm, speed_max,
                   dict(at or {}), progress or Progress(), station_xy, view.layout)


def initial_snapshot(seed: int, scenario=None) -> MissionSnapshot:
    """The start of the mission scenario ``seed`` of ``mission/hut`` (as its first observation).

    Args:
        seed: The scenario seed (the suite task's ``random``).
        scenario: A scenario file's world to start from instead (``hut_mj.suite.scenario``).

    Returns:
        The snapshot at time 0.
    """
    from hut_mj import suite

    kwargs = {"random": seed} if scenario is None else {"random": seed, "scenario": scenario}
    observation = suite.load("mission", "hut", task_kwargs=kwargs).reset().observation
    layout = DEFAULT_LAYOUT if scenario is None else scenario.layout()
    return MissionSnapshot.from_observation(MissionView(observation, layout), 0.0)


def _envelopes(layout: Layout = DEFAULT_LAYOUT):
    return [hut_mj.find_aircraft(hut_mj.load_airframe(airframe)).envelope for airframe in layout.airframes]


def target_locations(snapshot: MissionSnapshot) -> list[int]:
    """Per target (suite units ``layout.target_rows``): the index of the task location it sits on
    (the layout's ``target_at``, or the one nearest to the target's row in ``snapshot.units``: for
    a team on its picture, where it believes the target stands)."""
    layout = snapshot.layout
    if layout.target_at is not None:
        return list(layout.target_at)
    units = UnitRows(snapshot.units)
    return [int(np.argmin(np.linalg.norm(snapshot.task_locations - units.xy[k], axis=1)))
            for k in layout.target_rows]


def threat_field(units: situation.Units, defends: Mapping[str, int]):
    """The planner's threat field (``planner.hut.ThreatField``) over ``units``: ``defends`` maps
    a place to the index (in ``units``) of the SAM site it can destroy. Every unit's threat at
    the points is computed once (``situation.unit_threats``) and combined
    (``situation.combine``) without the removed SAMs, for each SAM state the tables ask for."""
    cache: list = []  # (points, per-unit threats, Ts with every unit) of the latest points

    def field_at(points, removed: Iterable[str]) -> np.ndarray:
        if not cache or cache[0] is not points:
            tp = _unit_threats(np.asarray(points, float), units)
            cache[:] = [points, tp, situation.combine(tp)]
        tp, full = cache[1], cache[2]
        gone = [defends[place] for place in removed]
        if not gone:
            return full
        keep = np.ones(len(units), bool)
        keep[gone] = False
        out = full.copy()
        touched = np.flatnonzero((tp[:, gone] > 0.0).any(axis=1))  # the removed SAMs' cover only
        out[touched] = situation.combine(tp[touched][:, keep])
        return out
    return field_at


def _unit_threats(points: np.ndarray, units: situation.Units) -> np.ndarray:
    """``situation.unit_threats(points, units)`` (P, K), computed for each unit only at the points
    within its radar range's square (a unit's threat is exactly 0 beyond its radar range): the
    same numbers, in a fraction of the time when the units are spread over a large map (a team
    of several packages)."""
    out = np.zeros((len(points), len(units)))
    for u in range(len(units)):
        reach = units.radar_range[u]
        near = np.flatnonzero((np.abs(points[:, 0] - units.xy[u, 0]) < reach)
                              & (np.abs(points[:, 1] - units.xy[u, 1]) < reach))
        if len(near):
            out[near, u] = situation.unit_threats(points[near], units.subset([u]))[:, 0]
    return out


def build_world(snapshot: MissionSnapshot, packages: int = 1, spacing: float = 20_000.0) -> HUTWorld:
    """The planner's world of a mission snapshot (see the module docstring).

    Args:
        snapshot: The mission state.
        packages: Copies of the team and its scenario side by side (for planner benchmarks of
            larger teams: 10 aircraft are 2 packages, 20 are 4), sharing one base; package p
            is shifted by ``(p - (packages - 1) / 2) * spacing`` across the enemy direction
            and named as the planner names larger teams (``MAV2``, ``UAVz3``, ``TL5``, ``CT3``,
            ...). More than one package needs the start of a mission (time 0).
        spacing: Distance between packages, m.

    Returns:
        The world; plan times count from ``snapshot.time``.

    Raises:
        ValueError: ``packages`` below 1, or above 1 for a state in the middle of a mission.
    """
    if int(packages) != packages or packages < 1:
        raise ValueError(f"packages must be an integer >= 1, got {packages!r}")
    if packages > 1 and snapshot.time != 0.0:
        raise ValueError("only the start of a mission (time 0) can be tiled into packages")
    layout = snapshot.layout
    units, rows = threat_units(snapshot.units)
    team_rows, unit_rows = AircraftRows(snapshot.aircraft), UnitRows(snapshot.units)
    station_xy = snapshot.station_xy if snapshot.station_xy is not None else stations(snapshot.task_locations, units)
    base = np.asarray(layout.base, float)
    centre = np.mean(snapshot.task_locations, axis=0) - base
    across = np.array([-centre[1], centre[0]]) / max(float(np.linalg.norm(centre)), 1e-9)
    places = [Place(BASE, float(base[0]), float(base[1]))]
    aircraft, targets, far = [], [], []
    all_units, defends = [], {}
    lying = target_locations(snapshot)
    count, tcount = len(snapshot.task_locations), layout.targets
    decoys = snapshot.progress.decoys
    for package in range(packages):
        shift = (package - (packages - 1) / 2.0) * spacing * across
        tl_names = [f"TL{count * package + k + 1}" for k in range(count)]
        offset = sum(len(u) for u in all_units)
        all_units.append(situation.Units(units.xy + shift, units.radar_range, units.kill_radius,
                                         units.no_escape_radius))
        for area, place in enumerate(tl_names):
            sam = layout.defending_sam(area)
            if sam is not None and sam in rows:
                defends[place] = offset + rows.index(sam)
            xy = station_xy[area] + shift
            places.append(Place(place, float(xy[0]), float(xy[1]), area=f"A{count * package + area + 1}",
                                searched=place in snapshot.progress.searched, defended=place in defends))
        for i, (base_name, kind, formation) in enumerate(team_of(layout)):
            name = _package_name(base_name, package)
            xy = team_rows.xy[i]
            airframe = layout.airframes[i]
            position = snapshot.at.get(name)
            if position is None:
                position = _near(xy + shift, places, at_place_of(airframe))
            if position is None:
                position = f"At_{name}"
                far.append(Place(position, float(xy[0] + shift[0]), float(xy[1] + shift[1])))
            aircraft.append(AircraftSpec(
                name, kind, position, speed=float(min(TRANSIT_SPEED[airframe], snapshot.speed_max[i])),
                missiles=int(team_rows.missiles[i]),
                formation=None if formation is None else _package_name(formation, package),
                lost=not bool(team_rows.alive[i]), comm_ok=snapshot.comm[i]))
        for k, tl in enumerate(lying):
            target = f"CT{tcount * package + k + 1}"
            needed = mission_suite.HITS_TO_DESTROY[mission_suite.TARGET] - int(unit_rows.hits[k])
            decoy = target in decoys  # identified as a decoy: nothing more to do there
            targets.append(TargetSpec(target, tl_names[tl], missiles_needed=max(needed, 1),
                                      identified=decoy or target in snapshot.progress.identified,
                                      destroyed=decoy or not bool(unit_rows.alive[k]),
                                      assessed=decoy or target in snapshot.progress.assessed))
    places += far
    field_units = situation.Units(np.concatenate([u.xy for u in all_units]),
                                  np.concatenate([u.radar_range for u in all_units]),
                                  np.concatenate([u.kill_radius for u in all_units]),
                                  np.concatenate([u.no_escape_radius for u in all_units]))
    tables = build_tables(places, threat_field(field_units, defends), tuple(defends))
    return HUTWorld(tuple(places), tuple(targets), tuple(aircraft), tables, time=snapshot.time,
                    planned=snapshot.progress.planned, name=f"hut-{len(aircraft)}")


def _package_name(name: str, package: int) -> str:
    """``MAV`` -> ``MAV2``; ``UAVzd1`` -> ``UAVzd3``; ``Formation2`` -> ``Formation4`` in package 1
    (``hut_mj.suite.scenario.package_name``, which tiles scenario files the same way)."""
    return package_name(name, package)


def _near(xy: np.ndarray, places: list[Place], within: float) -> str | None:
    """The first place within ``within`` m of ``xy``, if any."""
    for place in places:
        if math.hypot(xy[0] - place.x, xy[1] - place.y) < within:
            return place.name
    return None
