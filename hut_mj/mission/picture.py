"""The team's picture of the enemy: intelligence with errors, the aircraft's sensors, the data
link, and the MAV pilot's own channel.

Ground truth is the mission suite's: every unit it simulates, pop-ups once active. What the team
knows of it (parameters in ``team_model.toml``, sections ``intel``, ``sensors``, ``feed``):

* **Intelligence** at the start, drawn per mission seed (the same in every mode, so missions
  stay paired): each fixed SAM or radar site is *missed* (not listed) with probability
  ``missed``; else it is *stale* with probability ``stale`` (it moved 1-2 km since it was
  reported, and is listed where it was); else it is listed with a position error of
  N(0, ``position_sd``) per axis. Pop-ups are never listed. With probability ``decoy`` one
  critical target is reported at a task location where only a decoy stands (the real one
  stands where the suite put it). Every probability and the error are multiplied by
  ``error_scale`` (0: a perfect picture).
* **Sensors**: every decision, each living aircraft detects each site at distance d < its
  ``range`` with probability ``rate (1 - d / range)``: it then knows the site's kind and its
  position within ``position_sd``. A listed position the sensor looks at from closer than half
  its range, with nothing within ``resolve`` of it, is found empty the same way (a stale or
  wrong listing is dropped). A wide-area detection of a critical target where the team expects
  none is a *contact*; an EO look (within ``eo_range``) at a decoy, or an identification at its
  place, shows it for what it is. Detections are associated with the right site ([design]).
* **The data link**: what an aircraft detects reaches the team's shared picture at the first
  decision its link is up (at once for most; after the failure for a UAV whose link is down).
* **The pilot's channel**: the MAV's pilot sees the shared picture (the MAV's link never fails)
  and an off-board feed: each emitter (SAM and radar sites, pop-ups) is tracked by the feed
  with probability ``coverage``, reported ``delay`` s after it changes (appears, falls), with a
  fixed position error of ``position_sd``. The feed reaches the cockpit, not the UAVs'
  autonomy; the pilot may report a site (``report``), which puts the feed's position in the
  shared picture.

:meth:`Picture.team` and :meth:`Picture.pilot` are suite observations with the ``units`` rows
replaced by what the team (or the pilot) believes (a row unknown to it inactive, as an empty
pop-up slot) and the Ts column of ``aircraft`` recomputed over those units, so every part above
(the planner's world, alerts, orders, steering, what-if projections) reads the picture as it
reads the suite's observation. A what-if projection flies on a :meth:`Picture.fork`, which
knows nothing the team does not.
"""

from __future__ import annotations

import collections
import math
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import hut_mj
from hut_mj import situation
from hut_mj.mission.messages import ContactSeen, DecoyFound, Event, SiteDetected, SiteMoved, SiteNotFound, SiteReported
from hut_mj.mission.team_model import TEAM_MODEL, TeamModel
from hut_mj.suite import mission as mission_suite
from hut_mj.suite.mission_view import (AIRCRAFT, POPUP_ROWS, RADAR_ROWS, SAM_ROWS, TARGET_ROWS, UNIT, UNITS,
                                       MissionView, unit_name)

#: The fixed sites intelligence may list.
FIXED_SITES = SAM_ROWS + RADAR_ROWS
#: The emitters the feed may track.
EMITTERS = SAM_ROWS + RADAR_ROWS + POPUP_ROWS
#: The sites a pilot may report, by name.
REPORTABLE: tuple[str, ...] = tuple(unit_name(row) for row in EMITTERS)


@dataclass(frozen=True)
class PictureConfig:
    """What the team's picture gets wrong and what the pilot's channel adds.

    Attributes:
        enabled: ``False``: the team sees the suite's ground truth (the picture of earlier
            versions; an ablation).
        error_scale: Multiplies the intelligence errors (``team_model.toml`` ``intel``); ``None``:
            the model's.
        coverage: The feed's coverage; ``None``: the model's; 0: no feed (no information the
            team lacks).
        model: The team model (parameters).
    """

    enabled: bool = True
    error_scale: float | None = None
    coverage: float | None = None
    model: TeamModel = field(default=TEAM_MODEL, compare=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("error_scale", "coverage"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and not isinstance(value, bool)
                                          and math.isfinite(value) and value >= 0):
                raise ValueError(f"PictureConfig.{name} must be a finite number >= 0 or None, got {value!r}")
        if self.coverage is not None and self.coverage > 1:
            raise ValueError(f"PictureConfig.coverage is a probability in [0, 1], got {self.coverage!r}")

    def to_dict(self) -> dict[str, Any]:
        return {"enabled": self.enabled, "error_scale": self.scale, "coverage": self.feed_coverage}

    @property
    def scale(self) -> float:
        return float(self.model.value("intel", "error_scale") if self.error_scale is None else self.error_scale)

    @property
    def feed_coverage(self) -> float:
        return float(self.model.value("feed", "coverage") if self.coverage is None else self.coverage)


@dataclass
class Intel:
    """What intelligence says at the start, and the ground truth it hides.

    Attributes:
        listed: Per unit row: listed by intelligence.
        xy: Per unit row: the listed position (targets: where the report puts them).
        decoy: ``(target row, task location index, (x, y))`` of the decoy, or ``None``.
        feed: Per unit row: the feed tracks it.
        feed_error: Per unit row: the feed's position error, m.
    """

    listed: np.ndarray
    xy: np.ndarray
    decoy: tuple[int, int, tuple[float, float]] | None
    feed: np.ndarray
    feed_error: np.ndarray


def _stream(seed: int, what: str) -> np.random.RandomState:
    return np.random.RandomState(zlib.crc32(f"picture:{what}:{int(seed)}".encode()))


def draw_intel(seed: int, truth: MissionView, config: PictureConfig) -> Intel:
    """The intelligence of mission ``seed`` (see the module docstring). The number of draws
    does not depend on their values or on the configuration, so every configuration of one seed
    draws the same numbers.

    Args:
        seed: The mission's seed.
        truth: The suite's first observation.
        config: The picture's configuration.
    """
    model, scale = config.model, config.scale
    intel = model.values("intel")
    random = _stream(seed, "intel")
    units = truth.units
    listed = np.zeros(UNITS, bool)
    xy = np.zeros((UNITS, 2))
    for row in FIXED_SITES:
        missed, stale, angle, distance, ex, ey = random.random_sample(6)
        true = units.xy[row]
        low, high = intel["stale_distance"]
        if missed < intel["missed"] * scale:
            continue
        listed[row] = True
        if stale < intel["stale"] * scale:
            r = low + (high - low) * distance
            xy[row] = true + r * np.array([math.cos(2 * math.pi * angle), math.sin(2 * math.pi * angle)])
        else:
            xy[row] = true + intel["position_sd"] * scale * _normal(ex, ey)
    for row in TARGET_ROWS:
        listed[row] = True
        xy[row] = units.xy[row]
    u, which, where = random.random_sample(3)
    decoy = None
    lying = [int(np.argmin(np.linalg.norm(truth.task_locations - units.xy[row], axis=1))) for row in TARGET_ROWS]
    empty = [k for k in range(len(truth.task_locations)) if k not in lying]
    if u < intel["decoy"] * scale and empty:
        row = TARGET_ROWS[min(int(which * len(TARGET_ROWS)), len(TARGET_ROWS) - 1)]
        place = empty[min(int(where * len(empty)), len(empty) - 1)]
        point = tuple(float(v) for v in truth.task_locations[place])
        decoy = (row, place, point)
        xy[row] = point
    feed_params = model.values("feed")
    feed = np.zeros(UNITS, bool)
    feed_error = np.zeros((UNITS, 2))
    for row in EMITTERS:
        covered, ex, ey = random.random_sample(3)
        feed[row] = covered < config.feed_coverage
        feed_error[row] = feed_params["position_sd"] * _normal(ex, ey)
    return Intel(listed, xy, decoy, feed, feed_error)


def _normal(u1: float, u2: float) -> np.ndarray:
    """Two standard normals from two uniforms (Box-Muller), so each costs a fixed two draws."""
    r = math.sqrt(-2.0 * math.log(max(u1, 1e-300)))
    return np.array([r * math.cos(2 * math.pi * u2), r * math.sin(2 * math.pi * u2)])


@dataclass
class Belief:
    """What one holder (the team, or one aircraft before its link delivers) believes of the units.

    Attributes:
        known: Per unit row: believed to exist.
        xy: Per unit row: the believed position.
        confirmed: Per unit row: seen by a sensor (or reported from the feed), not only listed.
        source: Per unit row: ``intel``, the aircraft that saw it, ``pilot``, or ``""``.
    """

    known: np.ndarray
    xy: np.ndarray
    confirmed: np.ndarray
    source: list[str]

    @classmethod
    def empty(cls) -> Belief:
        return cls(np.zeros(UNITS, bool), np.zeros((UNITS, 2)), np.zeros(UNITS, bool), [""] * UNITS)

    def copy(self) -> Belief:
        return Belief(self.known.copy(), self.xy.copy(), self.confirmed.copy(), list(self.source))


class Picture:
    """One mission's picture (see the module docstring).

    Args:
        seed: The mission's seed (its intelligence and its sensors' draws).
        truth: The suite's first observation.
        config: What the picture gets wrong.
        team: (name, airframe, ...) per aircraft, in team order (a layout's ``aircraft``);
            default the seeded scenarios' five. Each senses with its airframe's sensor.

    Attributes:
        shared: The team's shared picture.
        decoys_found: Targets found to stand at a decoy's place (target row -> place index).
        contacts: Task locations (index) where a target was seen that the team did not expect.
        events: What the last update (or report) changed, as typed events.
    """

    def __init__(self, seed: int, truth, config: PictureConfig | None = None, team=None):
        self.config = config or PictureConfig()
        truth = MissionView(truth)
        team = hut_mj.TEAM if team is None else tuple(team)
        self.names = tuple(member[0] for member in team)
        self.sensors = [self.config.model.values("sensors", member[1]) for member in team]
        self.resolve = float(self.config.model.value("intel", "resolve"))
        self.intel = draw_intel(seed, truth, self.config)
        self.random = _stream(seed, "sensors")
        self.shared = Belief.empty()
        for row in range(UNITS):
            if self.intel.listed[row]:
                self.shared.known[row], self.shared.source[row] = True, "intel"
                self.shared.xy[row] = self.intel.xy[row]
        self.local = [dict() for _ in self.names]  # per aircraft: row -> xy or None (found empty)
        self.local_decoys: list[set[int]] = [set() for _ in self.names]
        self.local_contacts: list[dict[int, tuple[float, float]]] = [dict() for _ in self.names]
        self.decoys_found: dict[int, int] = {}
        self.not_at: dict[int, set[int]] = {}  # target row -> places it is known not to stand at
        self.guessed: set[int] = set()  # target rows believed at a guessed place
        self.contacts: dict[int, tuple[float, float]] = {}
        self.delay = float(self.config.model.value("feed", "delay"))
        self.history: collections.deque = collections.deque(maxlen=int(math.ceil(self.delay)) + 1)
        self.history.append((truth.units.active.copy(), truth.units.alive.copy()))
        self.events: list[Event] = []
        self.truthful = True  # a fork for projections sets False: no hidden truth
        self.bind(truth)

    def fork(self) -> Picture:
        """A picture that goes on from this one's with nothing the team does not know: the
        decoys it has not found are no decoys, there is no feed (what a projection flies)."""
        other = Picture.__new__(Picture)
        other.__dict__.update(self.__dict__)
        other.intel = Intel(self.intel.listed.copy(), self.intel.xy.copy(),
                            self.intel.decoy if self.intel.decoy and self.intel.decoy[0] in self.decoys_found else None,
                            np.zeros(UNITS, bool), self.intel.feed_error.copy())
        other.random = np.random.RandomState()
        other.random.set_state(self.random.get_state())
        other.shared = self.shared.copy()
        other.local = [dict(d) for d in self.local]
        other.local_decoys = [set(s) for s in self.local_decoys]
        other.local_contacts = [dict(d) for d in self.local_contacts]
        other.decoys_found, other.contacts = dict(self.decoys_found), dict(self.contacts)
        other.not_at = {row: set(places) for row, places in self.not_at.items()}
        other.guessed = set(self.guessed)
        other.history = collections.deque(self.history, maxlen=self.history.maxlen)
        other.events = []
        other.truthful = False
        return other

    # ------------------------------------------------------------------ one decision

    def update(self, truth) -> list[Event]:
        """Sense, deliver over the data link, and note what changed.

        Args:
            truth: The suite's observation of this decision.

        Returns:
            The events (also in :attr:`events`): sites detected, moved or not found, decoys,
            contacts.
        """
        truth = MissionView(truth)
        self.bind(truth)
        self.events = []
        self.history.append((truth.units.active.copy(), truth.units.alive.copy()))
        n = len(self.names)
        detect, empty = self.random.random_sample((n, UNITS)), self.random.random_sample((n, UNITS))
        noise = self.random.standard_normal((n, UNITS, 2))
        look = self.random.random_sample(n)
        units = truth.units
        exists = units.active & (units.alive | np.isin(np.arange(UNITS), TARGET_ROWS))
        for i in range(n):
            if not truth.aircraft.alive[i]:
                continue
            sensor = self.sensors[i]
            here = truth.aircraft.xy[i]
            distance = np.linalg.norm(units.xy - here, axis=1)
            chance = sensor["rate"] * np.clip(1.0 - distance / sensor["range"], 0.0, None)
            for row in np.flatnonzero(exists & (detect[i] < chance)):
                row = int(row)
                if row in TARGET_ROWS:
                    self._target_seen(i, row, units.xy[row])
                else:
                    self.local[i][row] = tuple(units.xy[row] + sensor["position_sd"] * noise[i, row])
            believed = self.shared.known & ~self.shared.confirmed
            away = np.linalg.norm(self.shared.xy - here, axis=1)
            chance = sensor["rate"] * np.clip(1.0 - away / (0.5 * sensor["range"]), 0.0, None)
            for row in np.flatnonzero(believed & (empty[i] < chance)):
                row = int(row)
                if row in TARGET_ROWS or row in self.local[i]:
                    continue
                if not (exists[row] and math.dist(units.xy[row], self.shared.xy[row]) <= self.resolve):
                    self.local[i][row] = None
            decoy = self.intel.decoy
            if decoy is not None and decoy[0] not in self.decoys_found and self.truthful:
                d = math.dist(here, decoy[2])
                if look[i] < sensor["rate"] * max(0.0, 1.0 - d / sensor["eo_range"]):
                    self.local_decoys[i].add(decoy[0])
        for i in range(n):
            if truth.aircraft.alive[i] and truth.link(i):
                self._deliver(i)
        return list(self.events)

    def _target_seen(self, i: int, row: int, xy) -> None:
        if math.dist(self.shared.xy[row], xy) <= self.resolve:
            return
        place = int(np.argmin([math.dist(xy, p) for p in self._places]))
        self.local_contacts[i][place] = (float(xy[0]), float(xy[1]))

    @property
    def _places(self) -> np.ndarray:
        return self._task_locations

    def _deliver(self, i: int) -> None:
        by = self.names[i]
        for row, xy in sorted(self.local[i].items()):
            self._learn(row, xy, by)
        self.local[i] = {}
        for place, xy in sorted(self.local_contacts[i].items()):
            if place not in self.contacts:
                self.contacts[place] = xy
                self.events.append(ContactSeen(f"TL{place + 1}", by))
        self.local_contacts[i] = {}
        for row in sorted(self.local_decoys[i]):
            self.reveal_decoy(row, by)
        self.local_decoys[i] = set()

    def _learn(self, row: int, xy, by: str) -> None:
        shared = self.shared
        if xy is None:
            if shared.known[row] and not shared.confirmed[row]:
                shared.known[row], shared.source[row] = False, ""
                self.events.append(SiteNotFound(row, by))
            return
        was_known, old = bool(shared.known[row]), shared.xy[row].copy()
        shared.known[row], shared.confirmed[row], shared.source[row] = True, True, by
        shared.xy[row] = xy
        if row in POPUP_ROWS:
            return  # the monitor reports a pop-up as it appears in the picture
        if not was_known:
            self.events.append(SiteDetected(row, float(xy[0]), float(xy[1]), by))
        elif math.dist(old, xy) > self.resolve:
            self.events.append(SiteMoved(row, float(xy[0]), float(xy[1]), by, float(math.dist(old, xy))))

    # ------------------------------------------------------------------ targets and decoys

    def reveal_decoy(self, row: int, by: str) -> bool:
        """Whether target ``row`` is believed at a decoy's place; if so, the team learns it (an
        EO look there) and believes the target elsewhere (:meth:`_place_displaced`)."""
        decoy = self.intel.decoy
        if decoy is None or decoy[0] != row or math.dist(self.shared.xy[row], decoy[2]) > self.resolve:
            return False
        self._not_there(row, decoy[1], by, decoy=True)
        return True

    def _not_there(self, row: int, place: int, by: str, decoy: bool) -> None:
        self.not_at.setdefault(row, set()).add(place)
        if decoy:
            self.decoys_found[row] = place
        self.events.append(DecoyFound(unit_name(row), f"TL{place + 1}", by, decoy))
        self._place_displaced()

    def _place_displaced(self) -> None:
        """Every target believed at a place it is known not to stand at, or only guessed at, is
        believed elsewhere: at a contact no other target is believed at, else (when its place is
        ruled out) at the task location nearest the base that no target is believed at and that
        it is not known to be absent from: a guess."""
        for row, gone in sorted(self.not_at.items()):
            here = int(np.argmin(np.linalg.norm(self._places - self.shared.xy[row], axis=1)))
            if here not in gone and row not in self.guessed:
                continue
            others = {int(np.argmin(np.linalg.norm(self._places - self.shared.xy[r], axis=1)))
                      for r in TARGET_ROWS if r != row}
            free = [k for k in sorted(self.contacts) if k not in others and k not in gone]
            if free:
                self.shared.xy[row] = self.contacts[free[0]]
                self.guessed.discard(row)
                continue
            if here not in gone:
                continue  # keep the guess until a contact or a look rules it out
            candidates = [k for k in range(len(self._places)) if k not in others and k not in gone]
            if candidates:
                k = min(candidates, key=lambda c: float(np.linalg.norm(self._places[c])))
                self.shared.xy[row] = self._places[k]
                self.guessed.add(row)

    def searched(self, place: str, by: str) -> None:
        """A search of task location ``place`` (``TL2``) finished: a target standing there
        that the team did not expect there is a contact (the domain's search detects the
        targets of its place)."""
        if not self.truthful:
            return
        k = int(place[2:]) - 1
        for row in TARGET_ROWS:
            xy = self._truth_xy[row]
            if (int(np.argmin(np.linalg.norm(self._places - xy, axis=1))) == k and k not in self.contacts
                    and math.dist(self.shared.xy[row], xy) > self.resolve):
                self.contacts[k] = (float(xy[0]), float(xy[1]))
                self.events.append(ContactSeen(place, by))
        self._place_displaced()

    def identify(self, row: int, by: str) -> bool:
        """An identification of target ``row`` at its believed place: ``True`` when the target
        stands there, ``False`` when a decoy does or nothing does (the team learns so and
        believes it elsewhere)."""
        if not self.truthful or math.dist(self.shared.xy[row], self._truth_xy[row]) <= self.resolve:
            return True
        if not self.reveal_decoy(row, by):
            place = int(np.argmin(np.linalg.norm(self._places - self.shared.xy[row], axis=1)))
            self._not_there(row, place, by, decoy=False)
        return False

    # ------------------------------------------------------------------ the pilot

    def feed_rows(self, time: float) -> dict[int, tuple[float, float]]:
        """The sites the feed shows now (row -> position): tracked, and active and alive as of
        ``delay`` s ago."""
        if not self.truthful:
            return {}
        active, alive = self.history[0]
        return {row: tuple(self._truth_xy[row] + self.intel.feed_error[row]) for row in EMITTERS
                if self.intel.feed[row] and active[row] and alive[row]}

    def report(self, row: int, xy) -> Event:
        """The pilot reports a site at ``xy`` (the feed's position): the team's picture takes it."""
        shared = self.shared
        shared.known[row], shared.confirmed[row], shared.source[row] = True, True, "pilot"
        shared.xy[row] = xy
        event = SiteReported(row, float(xy[0]), float(xy[1]))
        self.events.append(event)
        return event

    def discrepancies(self, time: float) -> dict[int, tuple[float, float]]:
        """The feed's sites that the team's picture lacks or misplaces (by more than the
        initiative's ``misplaced``): what the pilot knows that the team does not."""
        limit = float(self.config.model.value("initiative", "misplaced"))
        out = {}
        for row, xy in self.feed_rows(time).items():
            if not self.shared.known[row] or math.dist(self.shared.xy[row], xy) > limit:
                out[row] = xy
        return out

    # ------------------------------------------------------------------ the views

    def bind(self, truth) -> None:
        """Read what the views copy from the suite's observation of this decision."""
        truth = MissionView(truth)
        self._truth = truth
        self._truth_xy = truth.units.xy
        self._task_locations = np.asarray(truth.task_locations, float)

    def team(self) -> dict[str, np.ndarray]:
        """The team's picture as a suite observation (see the module docstring)."""
        return self._view(self.shared.known, self.shared.xy)

    def pilot(self, time: float) -> dict[str, np.ndarray]:
        """The pilot's picture: the shared one, and the feed where the team lacks a site or
        knows it only from intelligence."""
        known, xy = self.shared.known.copy(), self.shared.xy.copy()
        for row, point in self.feed_rows(time).items():
            if not known[row] or not self.shared.confirmed[row]:
                known[row], xy[row] = True, point
        return self._view(known, xy)

    def _view(self, known: np.ndarray, xy: np.ndarray) -> dict[str, np.ndarray]:
        truth = self._truth
        observation = {key: np.array(truth[key], copy=True) for key in truth.observation}
        units = observation["units"]
        units[:, UNIT["x"]] = np.where(known, xy[:, 0], 0.0)
        units[:, UNIT["y"]] = np.where(known, xy[:, 1], 0.0)
        for column in ("alive", "hits", "radar_range", "active"):
            units[:, UNIT[column]] = np.where(known, units[:, UNIT[column]], 0.0)
        units[:, UNIT["active"]] = known.astype(float)
        aircraft = observation["aircraft"]
        sams = mission_suite.units_from_observation(units, sams_only=True)
        aircraft[:, AIRCRAFT["threat"]] = situation.combined_threat(aircraft[:, :2], sams) if len(sams) else 0.0
        return observation
