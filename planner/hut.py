"""The HUT (human-UAVs teamwork) domain: the paper's mission as an HTN domain and problem.

Team (paper): 1 MAV (manned; wide-area and EO sensors, 2 missiles, EW pod, anti-radiation
missiles), 2 UAV_Z (sensors only) and 2 UAV_ZD (sensors and 2 missiles) in two formations:
UAVz1 and UAVzd1 in Formation1, UAVz2 and UAVzd2 in Formation2. Mission: 4 task locations
TL1..TL4 in enemy areas A1..A4, 2 critical targets to destroy with minimal UAV loss.

Larger teams (for the benchmark) repeat this *package* of 5 aircraft, 4 task locations and 2
targets side by side: 10 aircraft are 2 packages, 20 are 4. Every aircraft may be tasked
anywhere.

Decomposition (methods from the whole mission down to actions)::

    WholeMission -> PlanMission, ClearLocation(tl) for every task location, ReturnAll
    ClearLocation(tl) -> Reconnoitre(tl), then Neutralise(t) for every target at tl
    Reconnoitre(tl)   -> FormationRecon (scout searches, escort supports) | SoloRecon
    Neutralise(t)     -> Identify(t), Attack(t), Assess(t)              (fully ordered)
    Identify(t)       -> IdentifyConfirmed (UAV on station + MAV confirms) | IdentifyAlone
    Attack(t)         -> Strike | JamAndStrike (MAV jams the SAM) | SuppressAndStrike (ARM)
    Assess(t)         -> AssessBy
    ReturnAll         -> ReturnToBase(a) for every aircraft
    Goto(a, l)        -> Fly | TakeOffAndFly

Actions: plan_mission, take_off, fly_to, search, search_escorted, identify,
identify_confirmed, jam, fire_arm, strike, assess, return_to_base. Durations come from distances and
speeds, costs from fuel, threat exposure (radar and SAM threat fields, the D3QN section's
threat model) and the IA table's success probabilities. Weapons and sensors constrain who can
do what; the IA table prunes the rest. Design choices the paper leaves open are listed in
``docs/planner.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from planner.errors import DomainError
from planner.ia import IATable, OPD, cell, table_from_rows
from planner.lang import (
    Action,
    AnyOf,
    Assign,
    Attr,
    Check,
    Decrease,
    Domain,
    Eq,
    ForEach,
    Ge,
    IAUse,
    In,
    Method,
    Ne,
    Subtask,
    Task,
    Update,
    dynamic,
    static,
    static_set,
)
from planner.problem import Problem, StateChange
from planner.social import SocialRules, UndesirableSequence

# --------------------------------------------------------------------------------------------
# Scenario data
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AircraftKind:
    """Performance and equipment of one kind of aircraft.

    Attributes:
        name: ``"MAV"``, ``"UAV_Z"`` or ``"UAV_ZD"`` (also the IA-table column).
        speed: Cruise speed, km per time step (one step = one minute).
        fuel_capacity: Fuel units at take-off.
        fuel_per_km: Fuel units burnt per km.
        risk_weight: Cost per unit of threat exposure (losing the MAV fails the mission, so its
            weight is highest).
        sensors: Sensor kinds: ``wide_area`` (search), ``eo`` (identify, assess), ``ir``.
        missiles: Ground-attack missiles carried.
        arm_missiles: Anti-radiation missiles carried.
        ew_pod: Carries an electronic-warfare (jamming) pod.
    """

    name: str
    speed: float
    fuel_capacity: float
    fuel_per_km: float
    risk_weight: float
    sensors: frozenset[str]
    missiles: int
    arm_missiles: int = 0
    ew_pod: bool = False


#: The paper's three kinds. UAV_Z has detection sensors only, hence no missiles (the paper's
#: "every aircraft carries 2 missiles, 10 in all" counts missiles UAV_Z cannot fire; we follow
#: "2 missiles per armed aircraft").
DEFAULT_KINDS: dict[str, AircraftKind] = {
    "MAV": AircraftKind("MAV", speed=9.0, fuel_capacity=600.0, fuel_per_km=1.0, risk_weight=4.0,
                        sensors=frozenset({"wide_area", "eo"}), missiles=2, arm_missiles=2, ew_pod=True),
    "UAV_Z": AircraftKind("UAV_Z", speed=6.0, fuel_capacity=400.0, fuel_per_km=0.5, risk_weight=1.0,
                          sensors=frozenset({"wide_area", "eo", "ir"}), missiles=0),
    "UAV_ZD": AircraftKind("UAV_ZD", speed=6.0, fuel_capacity=400.0, fuel_per_km=0.6, risk_weight=1.2,
                           sensors=frozenset({"eo", "ir"}), missiles=2),
}


@dataclass(frozen=True)
class ThreatUnit:
    """A red radar or SAM site; threat model of the paper's path-planner section.

    Attributes:
        name: Unit name.
        x: Position east, km.
        y: Position north, km.
        radar_range: Maximum radar detection range RRmax, km.
        kill_range: Missile kill-zone radius RMmax, km (0 for a radar station).
        no_escape_range: No-escape radius RMkmax, km (0 for a radar station).
        defends: Task location whose SAM this is (jamming or suppressing it there removes it).
    """

    name: str
    x: float
    y: float
    radar_range: float
    kill_range: float = 0.0
    no_escape_range: float = 0.0
    defends: str | None = None

    def threat(self, distance: float) -> float:
        """Threat level Tp(D) in [0, 1] at a distance ``D`` from the unit.

        0 outside RRmax; rises linearly to 0.3 at RMmax across the radar zone; then linearly to
        1 at RMkmax across the kill zone; 1 inside the no-escape zone ([design] linear shape).

        Args:
            distance: Distance to the unit, km.

        Returns:
            The threat level.
        """
        if distance >= self.radar_range:
            return 0.0
        if self.kill_range <= 0.0:
            return 0.3 * (self.radar_range - distance) / self.radar_range
        if distance > self.kill_range:
            return 0.3 * (self.radar_range - distance) / (self.radar_range - self.kill_range)
        if distance > self.no_escape_range:
            return 0.3 + 0.7 * (self.kill_range - distance) / (self.kill_range - self.no_escape_range)
        return 1.0


@dataclass(frozen=True)
class LocationSpec:
    """A place: the base or a task location.

    Attributes:
        name: ``"Base"`` or ``"TL<n>"``.
        x: East, km.
        y: North, km.
        area: Enemy area (``"A<n>"``), empty for the base.
        search_time: Time steps a wide-area search takes.
    """

    name: str
    x: float
    y: float
    area: str = ""
    search_time: float = 4.0


@dataclass(frozen=True)
class TargetSpec:
    """A critical target.

    Attributes:
        name: ``"CT<n>"``.
        location: Task location it is at.
        missiles_needed: Missiles one strike must fire to destroy it.
    """

    name: str
    location: str
    missiles_needed: int = 2


@dataclass(frozen=True)
class HUTCosts:
    """Cost constants of the HUT actions (all [design]).

    Attributes:
        fuel: Cost per fuel unit.
        dwell: Cost per unit of risk weight x threat x time step spent at a place.
        failure_penalty: Cost of a failed subtask, times its failure probability from the IA
            capacities and the threat.
        missile: Cost per ground-attack missile fired.
        arm_missile: Cost per anti-radiation missile fired.
        jam_factor: Share of a SAM's threat left while it is jammed.
        escort_factor: Share of the threat exposure left for an escorted search.
        take_off: Cost of a take-off.
        land: Cost of a landing (part of ``return_to_base``).
    """

    fuel: float = 0.05
    dwell: float = 0.5
    failure_penalty: float = 10.0
    missile: float = 2.0
    arm_missile: float = 10.0
    jam_factor: float = 0.3
    escort_factor: float = 0.6
    take_off: float = 0.5
    land: float = 0.5


@dataclass
class HUTScenario:
    """The HUT mission, parameterised by team size.

    Attributes:
        n_aircraft: Team size, a multiple of 5 (one package of MAV + 2 formations per 5).
        kinds: Aircraft kinds.
        costs: Cost constants.
        package_spacing: East offset between packages, km.
    """

    n_aircraft: int = 5
    kinds: dict[str, AircraftKind] = field(default_factory=lambda: dict(DEFAULT_KINDS))
    costs: HUTCosts = field(default_factory=HUTCosts)
    package_spacing: float = 60.0

    def __post_init__(self) -> None:
        if self.n_aircraft < 5 or self.n_aircraft % 5:
            raise DomainError(
                f"HUT team size must be a positive multiple of 5 (MAV + 2 formations per package), "
                f"got {self.n_aircraft}"
            )

    @property
    def packages(self) -> int:
        """Number of 5-aircraft packages."""
        return self.n_aircraft // 5

    def aircraft(self) -> list[tuple[str, str, str | None]]:
        """``(name, kind, formation)`` for every aircraft, in paper naming.

        Returns:
            The team: ``MAV`` (``MAV2``, ... for more packages), ``UAVz<i>`` / ``UAVzd<i>`` in
            ``Formation<i>``.
        """
        team: list[tuple[str, str, str | None]] = []
        for package in range(self.packages):
            team.append(("MAV" if package == 0 else f"MAV{package + 1}", "MAV", None))
            for offset in (1, 2):
                index = 2 * package + offset
                team.append((f"UAVz{index}", "UAV_Z", f"Formation{index}"))
                team.append((f"UAVzd{index}", "UAV_ZD", f"Formation{index}"))
        return team

    def locations(self) -> list[LocationSpec]:
        """The base and the task locations (4 per package).

        Returns:
            ``Base`` first, then ``TL1``, ``TL2``, ...
        """
        centre = self.package_spacing * self.packages / 2.0
        places = [LocationSpec("Base", centre, 0.0)]
        layout = ((15.0, 35.0), (40.0, 40.0), (20.0, 65.0), (45.0, 70.0))
        for package in range(self.packages):
            x0 = self.package_spacing * package
            for offset, (dx, dy) in enumerate(layout, start=1):
                index = 4 * package + offset
                places.append(LocationSpec(f"TL{index}", x0 + dx, dy, area=f"A{index}"))
        return places

    def targets(self) -> list[TargetSpec]:
        """Critical targets: per package one at its second and one at its third location.

        Returns:
            ``CT1``, ``CT2``, ...
        """
        targets = []
        for package in range(self.packages):
            targets.append(TargetSpec(f"CT{2 * package + 1}", f"TL{4 * package + 2}"))
            targets.append(TargetSpec(f"CT{2 * package + 2}", f"TL{4 * package + 3}"))
        return targets

    def threats(self) -> list[ThreatUnit]:
        """Red units: a radar station in every area, a SAM site at each package's third
        location (the one the paper finds too difficult for the UAVs).

        Returns:
            The threat units.
        """
        units = []
        for place in self.locations()[1:]:
            index = int(place.name[2:])
            if (index - 1) % 4 == 2:
                units.append(ThreatUnit(f"SAM{index}", place.x + 5.0, place.y + 6.0, radar_range=25.0,
                                        kill_range=15.0, no_escape_range=6.0, defends=place.name))
            else:
                units.append(ThreatUnit(f"Radar{index}", place.x - 3.0, place.y + 4.0, radar_range=18.0))
        return units


# --------------------------------------------------------------------------------------------
# Static tables (distances and threat exposures)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HUTTables:
    """Precomputed geometry, stored as a static attribute of the ``Mission`` entity.

    Exposure of a leg is the integral of the combined threat Ts along the straight leg
    (threat x km). With SAMs jammed or suppressed, a leg's exposure is its exposure with every
    unit active minus, per inactive SAM, that SAM's share (its exposure difference) times
    ``1 - residual`` ([design] approximation of the product formula, exact for one SAM).

    Attributes:
        distance: Straight-line distance between places, km.
        exposure: Leg exposure with every red unit active.
        exposure_floor: Leg exposure with radars only (no SAM): a lower bound.
        sam_share: Per leg, per SAM-defended place: exposure that SAM adds.
        site_threat: Combined threat Ts at each place, every unit active.
        site_floor: Ts at each place with radars only.
        site_sam_share: Per place, per SAM-defended place: threat that SAM adds.
        defended: Places defended by a SAM.
        entry_floor: Per place: cheapest entry flight by any kind from any place, radars only.
        entry_own_sam: Per SAM-defended place: the same with its own SAM active.
        return_floor: Per aircraft kind: cheapest flight home from any place, radars only.
        entry_by_kind: Per (kind, place): cheapest entry flight from any place, radars only.
    """

    distance: dict[tuple[str, str], float]
    exposure: dict[tuple[str, str], float]
    exposure_floor: dict[tuple[str, str], float]
    sam_share: dict[tuple[str, str], dict[str, float]]
    site_threat: dict[str, float]
    site_floor: dict[str, float]
    site_sam_share: dict[str, dict[str, float]]
    defended: tuple[str, ...]
    entry_floor: dict[str, float] = field(default_factory=dict)
    entry_own_sam: dict[str, float] = field(default_factory=dict)
    return_floor: dict[str, float] = field(default_factory=dict)
    entry_by_kind: dict[tuple[str, str], float] = field(default_factory=dict)


def combined_threat(units: Sequence[ThreatUnit], x: float, y: float) -> float:
    """Ts = 1 - prod_i (1 - Tp_i): combined threat of independent units at a point.

    Args:
        units: Red units.
        x: East, km.
        y: North, km.

    Returns:
        Ts in [0, 1].
    """
    survive = 1.0
    for unit in units:
        survive *= 1.0 - unit.threat(math.hypot(x - unit.x, y - unit.y))
    return 1.0 - survive


def leg_exposure(units: Sequence[ThreatUnit], start: LocationSpec, end: LocationSpec, samples: int = 40) -> float:
    """Integral of Ts along a straight leg (midpoint rule).

    Args:
        units: Red units.
        start: Origin.
        end: Destination.
        samples: Number of midpoint samples.

    Returns:
        Exposure in threat x km.
    """
    length = math.hypot(end.x - start.x, end.y - start.y)
    if length == 0.0:
        return 0.0
    total = 0.0
    for i in range(samples):
        f = (i + 0.5) / samples
        total += combined_threat(units, start.x + f * (end.x - start.x), start.y + f * (end.y - start.y))
    return total * length / samples


def build_tables(scenario: HUTScenario) -> HUTTables:
    """Compute distances, exposures and threats for a scenario.

    Args:
        scenario: The scenario.

    Returns:
        The tables.
    """
    places = scenario.locations()
    units = scenario.threats()
    radars = [u for u in units if u.defends is None]
    sams = {u.defends: u for u in units if u.defends is not None}
    distance, exposure, floor, share = {}, {}, {}, {}
    for a in places:
        for b in places:
            if a.name == b.name:
                continue
            key = (a.name, b.name)
            distance[key] = math.hypot(b.x - a.x, b.y - a.y)
            exposure[key] = leg_exposure(units, a, b)
            floor[key] = leg_exposure(radars, a, b)
            share[key] = {
                place: exposure[key] - leg_exposure([u for u in units if u is not sam], a, b)
                for place, sam in sams.items()
            }
    site = {p.name: combined_threat(units, p.x, p.y) for p in places}
    site_floor = {p.name: combined_threat(radars, p.x, p.y) for p in places}
    site_share = {
        p.name: {place: site[p.name] - combined_threat([u for u in units if u is not sam], p.x, p.y)
                 for place, sam in sams.items()}
        for p in places
    }
    costs = scenario.costs
    base = places[0].name

    def leg_cost(kind: AircraftKind, key: tuple[str, str], exposure_of_leg: float) -> float:
        return costs.fuel * distance[key] * kind.fuel_per_km + kind.risk_weight * exposure_of_leg

    kinds = list(scenario.kinds.values())
    entry_floor = {
        p.name: min(leg_cost(k, key, floor[key]) for k in kinds for key in distance if key[1] == p.name)
        for p in places
    }
    entry_own = {
        place: min(leg_cost(k, key, floor[key] + share[key][place]) for k in kinds for key in distance if key[1] == place)
        for place in sams
    }
    return_floor = {
        k.name: min(leg_cost(k, key, floor[key]) for key in distance if key[1] == base) for k in kinds
    }
    entry_by_kind = {
        (k.name, p.name): min(leg_cost(k, key, floor[key]) for key in distance if key[1] == p.name)
        for k in kinds
        for p in places
    }
    return HUTTables(distance, exposure, floor, share, site, site_floor, site_share, tuple(sams),
                     entry_floor, entry_own, return_floor, entry_by_kind)


# --------------------------------------------------------------------------------------------
# IA table
# --------------------------------------------------------------------------------------------


def hut_ia_table() -> IATable:
    """The HUT interdependence-analysis table (the paper's Fig. 3, as data).

    Columns are aircraft kinds (``member_attribute="kind"``), so it serves any team size.

    Returns:
        The table.
    """
    g, y, o, r = "green", "yellow", "orange", "red"
    return table_from_rows(
        members=("MAV", "UAV_Z", "UAV_ZD"),
        member_attribute="kind",
        stages=[
            ("planning", [
                ("plan_mission", "Allocate task locations and approve the plan (human operator)",
                 {"MAV": cell(g, r, 0.95), "UAV_Z": cell(r, o, support_capacity=0.5),
                  "UAV_ZD": cell(r, o, support_capacity=0.5)},
                 OPD(("team positions, fuel and weapons on the MAV display",),
                     ("planned routes and task order of every UAV",),
                     ("operator assigns or vetoes task locations",))),
            ]),
            ("reconnaissance", [
                ("search", "Wide-area search of a task location",
                 {"MAV": cell(g, r, 0.8), "UAV_Z": cell(y, r, 0.9),
                  "UAV_ZD": cell(r, o, support_capacity=0.6)},
                 OPD(("sensor coverage and detections shared",),
                     ("search pattern and duration announced",),
                     ("operator can redirect the search area",))),
                ("identify", "Identify a detected target as critical",
                 {"MAV": cell(g, o, 0.9, 0.8), "UAV_Z": cell(y, r, 0.7), "UAV_ZD": cell(y, r, 0.6)},
                 OPD(("imagery of the detection sent to the MAV",),
                     ("UAV holds position until confirmation",),
                     ("operator confirms or rejects the identification",))),
            ]),
            ("attack", [
                ("jam", "Jam the air defences of a task location (EW pod)",
                 {"MAV": cell(g, r, 0.9), "UAV_Z": cell(r, r), "UAV_ZD": cell(r, r)},
                 OPD(("jamming on/off state broadcast",),
                     ("jamming window announced to strikers",),
                     ("operator starts and stops jamming",))),
                ("suppress", "Destroy a SAM radar with an anti-radiation missile",
                 {"MAV": cell(g, r, 0.85), "UAV_Z": cell(r, r), "UAV_ZD": cell(r, r)},
                 OPD(("SAM emissions shown",), ("launch announced",), ("operator authorises launch",))),
                ("strike", "Fire ground-attack missiles at an identified target",
                 {"MAV": cell(g, r, 0.85), "UAV_Z": cell(r, r), "UAV_ZD": cell(g, r, 0.85)},
                 OPD(("weapon state and target lock shown",),
                     ("strike announced with a veto window",),
                     ("operator can veto or order the strike",))),
            ]),
            ("assessment", [
                ("assess", "Battle-damage assessment of a struck target",
                 {"MAV": cell(y, r, 0.7), "UAV_Z": cell(g, r, 0.9), "UAV_ZD": cell(y, r, 0.7)},
                 OPD(("post-strike imagery shared",), ("assessment time announced",),
                     ("operator orders a re-strike or release",))),
                ("return_to_base", "Fly home and land",
                 {"MAV": cell(g, r), "UAV_Z": cell(g, r), "UAV_ZD": cell(g, r)},
                 OPD(("fuel and position shown",), ("return route announced",),
                     ("operator can hold an aircraft on station",))),
            ]),
        ],
    )


# --------------------------------------------------------------------------------------------
# Domain
# --------------------------------------------------------------------------------------------


#: Time steps a landing takes.
LANDING_TIME = 2.0


def _tables(view) -> HUTTables:
    return view.get("Mission", "tables")


def _costs(view) -> HUTCosts:
    return view.get("Mission", "costs")


def _removed_share(view, place: str) -> float:
    """How much of ``place``'s SAM threat is gone: 1 when suppressed, ``1 - jam_factor`` while
    jammed, 0 while active."""
    if not view.get(place, "defended"):
        return 1.0
    if view.get(place, "jammed"):
        return 1.0 - _costs(view).jam_factor
    return 0.0


def _leg_exposure(view, origin: str, dest: str) -> float:
    """Exposure of a leg in the current SAM states (only SAMs the leg passes near are read, so
    only those create causal links)."""
    tables = _tables(view)
    key = (origin, dest)
    value = tables.exposure[key]
    for place, share in tables.sam_share[key].items():
        if share > 1e-9:
            value -= _removed_share(view, place) * share
    return max(value, tables.exposure_floor[key])


def _site_threat(view, place: str) -> float:
    tables = _tables(view)
    value = tables.site_threat[place]
    for defended, share in tables.site_sam_share[place].items():
        if share > 1e-9:
            value -= _removed_share(view, defended) * share
    return max(value, tables.site_floor[place])


def _fuel_needed(view, aircraft: str, origin: str, dest: str) -> float:
    return _tables(view).distance[(origin, dest)] * view.get(aircraft, "fuel_per_km")


def _fly_cost(view, binding) -> float:
    aircraft, dest = binding["a"], binding["dest"]
    origin = view.get(aircraft, "position")
    costs = _costs(view)
    return (
        costs.fuel * _fuel_needed(view, aircraft, origin, dest)
        + view.get(aircraft, "risk_weight") * _leg_exposure(view, origin, dest)
    )


def _fly_duration(view, binding) -> float:
    aircraft, dest = binding["a"], binding["dest"]
    origin = view.get(aircraft, "position")
    return _tables(view).distance[(origin, dest)] / view.get(aircraft, "speed")


def _fly_min_cost(view, binding) -> float:
    """Cheapest possible entry into ``dest`` by this aircraft's kind from any other place."""
    return _tables(view).entry_by_kind[(view.get(binding["a"], "kind"), binding["dest"])]


def _has_fuel_for(view, binding) -> bool:
    aircraft, dest = binding["a"], binding["dest"]
    origin = view.get(aircraft, "position")
    base = view.get("Mission", "base")
    needed = _fuel_needed(view, aircraft, origin, dest)
    reserve = 0.0 if dest == base else _fuel_needed(view, aircraft, dest, base)
    return view.get(aircraft, "fuel") >= needed + reserve


def _release_jamming(writer, binding) -> None:
    aircraft = binding["a"]
    jammed = writer.get(aircraft, "jamming")
    if jammed is not None:
        writer.set(jammed, "jammed", False)
        writer.set(aircraft, "jamming", None)


def _failure_cost(view, subtask: str, performer: str, supporters: Sequence[str], place: str) -> float:
    table = view.ia_table
    if table is None:
        return 0.0
    probability = table.success_probability(subtask, performer, supporters, view, _site_threat(view, place))
    return _costs(view).failure_penalty * (1.0 - probability)


def _dwell_cost(view, aircraft: str, place: str, duration: float, factor: float = 1.0) -> float:
    return view.get(aircraft, "risk_weight") * _site_threat(view, place) * duration * factor * _costs(view).dwell


def _search_duration(view, binding) -> float:
    return view.get(binding["tl"], "search_time")


def _search_cost(view, binding) -> float:
    scout, place = binding["a"], binding["tl"]
    duration = _search_duration(view, binding)
    return _dwell_cost(view, scout, place, duration) + _failure_cost(view, "search", scout, (), place)


def _escorted_search_cost(view, binding) -> float:
    scout, escort, place = binding["scout"], binding["escort"], binding["tl"]
    duration = _search_duration(view, binding)
    factor = _costs(view).escort_factor
    return (
        _dwell_cost(view, scout, place, duration, factor)
        + _dwell_cost(view, escort, place, duration, factor)
        + _failure_cost(view, "search", scout, (escort,), place)
    )


def _target_place(view, binding) -> str:
    return view.get(binding["t"], "location")


def _identify_cost(view, binding) -> float:
    place = _target_place(view, binding)
    return _dwell_cost(view, binding["a"], place, 1.0) + _failure_cost(view, "identify", binding["a"], (), place)


def _confirmed_identify_cost(view, binding) -> float:
    place = _target_place(view, binding)
    return _dwell_cost(view, binding["a"], place, 1.0) + _failure_cost(view, "identify", binding["a"], (binding["s"],), place)


def _jam_cost(view, binding) -> float:
    return 1.0 + _dwell_cost(view, binding["j"], binding["tl"], 1.0)


def _arm_cost(view, binding) -> float:
    return _costs(view).arm_missile + _dwell_cost(view, binding["j"], binding["tl"], 1.0)


def _strike_cost(view, binding) -> float:
    place = _target_place(view, binding)
    missiles = view.get(binding["t"], "missiles_needed")
    return (
        _costs(view).missile * missiles
        + _dwell_cost(view, binding["a"], place, 1.0)
        + _failure_cost(view, "strike", binding["a"], (), place)
    )


def _assess_cost(view, binding) -> float:
    place = _target_place(view, binding)
    return _dwell_cost(view, binding["a"], place, 2.0) + _failure_cost(view, "assess", binding["a"], (), place)


def _mark_detections(writer, binding) -> None:
    for target in writer.get(binding["tl"], "targets"):
        writer.set(target, "detected", True)


def _location_cleared(view, binding) -> bool:
    place = binding["tl"]
    return view.get(place, "searched") and all(view.get(t, "assessed") for t in view.get(place, "targets"))


def _team_home(view, binding) -> bool:
    return all(view.get(a, "status") == "lost" or not view.get(a, "airborne") for a in view.entities("Aircraft"))


def _mission_done(view, binding) -> bool:
    return all(_location_cleared(view, {"tl": tl}) for tl in view.get("Mission", "locations")) and _team_home(view, binding)


def _min_risk(view) -> float:
    return min(kind.risk_weight for kind in view.get("Mission", "kinds"))


def _own_sam_active(view, place: str, binding_targets: int = 1) -> bool:
    """Whether ``place``'s own SAM is certainly active while it is reconnoitred and its (only)
    target identified: SAMs are only jammed or suppressed by attacks at their own place."""
    return (
        place in _tables(view).defended
        and view.get(place, "defended")
        and not view.get(place, "jammed")
        and binding_targets <= 1
    )


def _bound_threat(view, place: str, own_sam: bool) -> float:
    tables = _tables(view)
    return tables.site_floor[place] + (tables.site_sam_share[place][place] if own_sam else 0.0)


def _best_failure_cost(view, subtask: str, threat: float) -> float:
    """Least failure cost of a subtask: best performer and best single supporter of the table."""
    table = view.ia_table
    if table is None:
        return 0.0
    row = table.subtask(subtask)
    performers = [c.performing_capacity for c in row.cells.values() if c.can_perform_supported]
    supporters = [c.supporting_capacity for c in row.cells.values() if c.can_support]
    survive = 1.0 - min(max(threat, 0.0), 1.0)
    failure = (1.0 - max(performers, default=0.0) * survive) * (1.0 - max(supporters, default=0.0) * survive)
    return _costs(view).failure_penalty * failure


def _reconnoitre_bound(view, binding) -> float:
    """The search at a place not yet searched (its entry flight is counted once, with every
    other flight, by :func:`_flight_bound`)."""
    place = binding["tl"]
    if view.get(place, "searched"):
        return 0.0
    own_sam = _own_sam_active(view, place)
    threat = _bound_threat(view, place, own_sam)
    dwell = _min_risk(view) * threat * view.get(place, "search_time") * _costs(view).dwell
    dwell *= min(1.0, 2.0 * _costs(view).escort_factor)
    return dwell + _best_failure_cost(view, "search", threat)


# Pending actions whose preconditions put given aircraft at a place: action name -> (indices
# of those aircraft arguments, index of the place argument or of the target argument whose
# location it is, whether that argument is a target). ``Goto``/``fly_to`` name the place.
_NEEDS_AIRCRAFT = {
    "Goto": ((0,), 1, False),
    "fly_to": ((0,), 1, False),
    "search": ((0,), 1, False),
    "search_escorted": ((0, 1), 2, False),
    "jam": ((0,), 1, False),
    "fire_arm": ((0,), 1, False),
    "identify": ((0,), 1, True),
    "identify_confirmed": ((0,), 2, True),
    "strike": ((0,), 1, True),
    "assess": ((0,), 1, True),
}


@dataclass(frozen=True)
class _FlightData:
    """Static data of :func:`_flight_bound`, computed once per problem."""

    aircraft: tuple[str, ...]
    everyone: frozenset[str]
    keys: tuple[tuple[str, tuple[str, str], tuple[str, str], tuple[str, str]], ...]  # fact keys
    base: str
    target_place: dict[str, str]
    needed: dict[str, int]
    place_targets: dict[str, tuple[str, ...]]
    defended: frozenset[str]
    kind: dict[str, str]
    wide_area: frozenset[str]
    eo: frozenset[str]
    ew_pod: frozenset[str]
    entry: dict[tuple[str, str], float]  # (aircraft, place): cheapest entry, radars only
    entry_own: dict[tuple[str, str], float]  # (aircraft, SAM place): the same, its own SAM active
    leg: dict[tuple[str, str, str], float]  # (aircraft, origin, destination): radars only
    first: dict[tuple[str, str], float]  # (aircraft, origin): cheapest leg from it anywhere
    path: dict[tuple[str, str, str], float]  # (aircraft, origin, destination): cheapest legs chain
    path_own: dict[tuple[str, str, str], float]  # the same into a SAM place, last leg with its SAM
    return_floor: dict[str, float]  # aircraft: cheapest flight home from any place
    set_min: dict[tuple[frozenset[str], str], float]  # memo: (aircraft set, place) -> least entry
    take_off: float
    land: float
    home: dict[str, float]  # aircraft: land + cheapest flight home from any place


#: Per tables object (by id, with the object kept so the id stays its own): the static data.
_FLIGHT_DATA: dict[int, tuple[HUTTables, _FlightData]] = {}
#: The schema (one per planner) of the latest call and its data: the fast path.
_LAST_FLIGHT_DATA: list = []


def _flight_data(view) -> _FlightData:
    tables = _tables(view)
    cached = _FLIGHT_DATA.get(id(tables))
    if cached is not None and cached[0] is tables:
        return cached[1]
    costs = _costs(view)
    aircraft = tuple(view.entities("Aircraft"))
    kind = {a: view.get(a, "kind") for a in aircraft}
    places = {key[1] for key in tables.distance}
    entry, entry_own, leg, first = {}, {}, {}, {}
    for a in aircraft:
        per_km, risk = view.get(a, "fuel_per_km"), view.get(a, "risk_weight")
        for key in tables.distance:
            leg[(a,) + key] = costs.fuel * tables.distance[key] * per_km + risk * tables.exposure_floor[key]
        for origin in places:
            first[(a, origin)] = min(leg[(a,) + key] for key in tables.distance if key[0] == origin)
    path = {}
    for a in aircraft:  # Floyd-Warshall over the places, radars-only legs
        dist = {(o, d): (0.0 if o == d else leg[(a, o, d)]) for o in places for d in places}
        for k in places:
            for o in places:
                for d in places:
                    via = dist[(o, k)] + dist[(k, d)]
                    if via < dist[(o, d)]:
                        dist[(o, d)] = via
        for (o, d), value in dist.items():
            path[(a, o, d)] = value
    path_own = {}
    for a in aircraft:
        per_km, risk = view.get(a, "fuel_per_km"), view.get(a, "risk_weight")
        for sam_place in tables.defended:
            for o in places:
                path_own[(a, o, sam_place)] = min(
                    path[(a, o, k)] + costs.fuel * tables.distance[(k, sam_place)] * per_km
                    + risk * (tables.exposure_floor[(k, sam_place)] + max(tables.sam_share[(k, sam_place)][sam_place], 0.0))
                    for k in places if k != sam_place
                )
        for place in places:
            legs = [key for key in tables.distance if key[1] == place]
            entry[(a, place)] = min(
                costs.fuel * tables.distance[key] * per_km + risk * tables.exposure_floor[key] for key in legs
            )
            if place in tables.defended:
                entry_own[(a, place)] = min(
                    costs.fuel * tables.distance[key] * per_km
                    + risk * (tables.exposure_floor[key] + max(tables.sam_share[key][place], 0.0))
                    for key in legs
                )
    data = _FlightData(
        aircraft=aircraft,
        everyone=frozenset(aircraft),
        keys=tuple((a, (a, "position"), (a, "airborne"), (a, "status")) for a in aircraft),
        base=view.get("Mission", "base"),
        target_place={t: view.get(t, "location") for t in view.entities("Target")},
        needed={t: view.get(t, "missiles_needed") for t in view.entities("Target")},
        place_targets={p: tuple(view.get(p, "targets")) for p in view.entities("Location")},
        defended=frozenset(tables.defended),
        kind=kind,
        wide_area=frozenset(a for a in aircraft if "wide_area" in view.get(a, "sensors")),
        eo=frozenset(a for a in aircraft if "eo" in view.get(a, "sensors")),
        ew_pod=frozenset(a for a in aircraft if view.get(a, "ew_pod")),
        entry=entry,
        entry_own=entry_own,
        leg=leg,
        first=first,
        path=path,
        path_own=path_own,
        return_floor={a: tables.return_floor[kind[a]] for a in aircraft},
        set_min={},
        take_off=costs.take_off,
        land=costs.land,
        home={a: costs.land + tables.return_floor[kind[a]] for a in aircraft},
    )
    if len(_FLIGHT_DATA) > 64:
        _FLIGHT_DATA.clear()
    _FLIGHT_DATA[id(tables)] = (tables, data)
    return data


def _target_demands(view, target: str, data: _FlightData, ok: frozenset[str], stages: str) -> list[frozenset[str]]:
    """Sets of aircraft of which one must still be at ``target``'s place for its open stages
    among ``stages`` (letters: ``i`` identify, ``a`` attack, ``s`` assess)."""
    demands = []
    if "i" in stages and not view.get(target, "identified"):
        demands.append(data.eo & ok)
    if "a" in stages and not view.get(target, "destroyed"):
        needed = view.get(target, "missiles_needed")
        demands.append(frozenset(a for a in ok if view.get(a, "missiles") >= needed))
        place = view.get(target, "location")
        if view.get(place, "defended") and not view.get(place, "jammed"):
            demands.append(frozenset(a for a in ok if a in data.ew_pod or view.get(a, "arm_missiles") >= 1))
    if "s" in stages and not view.get(target, "assessed"):
        demands.append(data.eo & ok)
    return demands


#: Compound tasks on one target -> the stages (see :func:`_target_demands`) they still cover.
_TARGET_STAGES = {"Neutralise": "ias", "Identify": "i", "Attack": "a", "Assess": "s"}


class _ViewFacts:
    """Dynamic facts read through a view (the slow path of :func:`_flight_bound`)."""

    def __init__(self, view) -> None:
        self.view = view

    def __getitem__(self, key):
        return self.view.get(*key)


def _flight_bound(view, agenda, ordered: bool) -> float:
    """Least cost of the flights, take-offs and landings every completion of a search node
    still performs: HUT's agenda bound (:meth:`Domain.set_agenda_bound`). It covers
    ``fly_to`` and ``take_off`` (their ``min_cost`` is not counted by the search) and holds
    ``ReturnAll``'s share of ``return_to_base`` (``ReturnAll`` has no bound of its own).

    Demands, read off the pending tasks for every place ``L`` other than the base:

    * *pairs* ``(a, L)``: a pending ``Goto(a, L)``/``fly_to(a, L)`` or a pending action whose
      preconditions put ``a`` at ``L`` (``search``, ``jam``, ``strike``, ...), ``a`` not at
      ``L`` now ("pair aircraft": those with a pair);
    * *sets* ``D``: some aircraft of ``D`` must be at ``L`` later, for a pending compound task
      whose goal is open: a wide-area sensor for ``Reconnoitre(L)``, an EO sensor for
      ``Identify``/``Assess(t)``, enough missiles for ``Attack(t)`` and, at a defended unjammed
      place, an EW pod or an anti-radiation missile (``Neutralise`` and ``ClearLocation`` add
      their open stages). Every method of these tasks ends with such an action. Missiles only
      decrease and sensors are static, so ``D`` (operational aircraft, now) holds every aircraft
      that could serve. A set met by an aircraft at ``L`` now or by a pair aircraft is dropped;
      the others are *remaining* sets.

    The value is ``S + T + max(B1, B2) + launch``:

    * ``S``: per place, the largest over its remaining sets of the least ``entry(b, L)`` in the
      set (``entry``: fuel of the cheapest leg into ``L`` at ``b``'s burn rate plus ``b``'s risk
      weight times the leg's radars-only exposure, never above a ``fly_to(b, L)``'s cost);
    * ``T``: one take-off per grounded pair aircraft;
    * ``B1``: the pair flights ``sum entry(a, L)``, plus the larger of two bonuses (SAM: the
      first flight into a SAM place meets its SAM; first flight: a pair aircraft's next flight
      leaves from where it is), plus the returns (``R``: land plus cheapest flight home for
      each aircraft airborne now while ``ReturnAll`` is pending; for a grounded pair aircraft
      ahead of ``ReturnAll`` in an ordered search, its landing and flight home);
    * ``B2`` (ordered search, ``ReturnAll`` pending): whole journeys. Each pair aircraft, and
      each airborne aircraft in no remaining set, flies from where it is through the places its
      tasks need it at, in agenda order, to the base and lands: the sum of the cheapest chains
      of radars-only legs (the leg into a SAM place at its own SAM's cost where that aircraft
      makes the first flight in), plus ``R`` for the other airborne aircraft;
    * ``launch``: a remaining set of grounded aircraft only makes one of them take off (and,
      ordered, land after a flight home).

    Admissibility. Positions change only by ``fly_to`` and by ``return_to_base`` (to the base,
    skipped); ``airborne`` only by ``take_off`` and ``return_to_base``; ``jammed``/``defended``
    only by ``jam``/``fire_arm`` at the place, which need an aircraft there. (1) A pair is met
    in every completion with ``a`` away from ``L`` now, so a future ``fly_to(a, L)`` exists;
    distinct pairs are distinct actions. (2) A remaining set is met by no aircraft at ``L`` now
    and by no pair aircraft, so a ``fly_to(b, L)`` by a non-pair ``b`` follows: distinct from
    the pair flights, and from other places' flights by destination; the largest least
    ``entry`` is a lower bound on the non-pair flights into ``L``. (3) A grounded aircraft that
    must fly takes off once. (4) Returns: ``ReturnAll`` decomposes into ``ReturnToBase(a)``,
    which lands every aircraft airborne at that time with one ``return_to_base`` (flight home
    plus landing, or a landing after a ``fly_to`` the base, which no pair counts). An aircraft
    airborne now stays so until then; in an ordered (leftmost) search every task ahead of
    ``ReturnAll`` is done before it, so a grounded pair aircraft ahead of it has taken off by
    then. Each aircraft is counted once, by one of ``R``, the grounded-pair term, or ``launch``
    (a non-pair aircraft grounded now). (5) SAM bonus: with no aircraft at ``L`` and its SAM
    active and unjammed, the first flight into ``L`` comes before any ``jam``/``fire_arm``
    there, so it costs ``entry_own`` (the SAM's share added); it is a counted pair flight
    (bonus ``entry_own - entry``), the counted set flight (bonus ``least entry_own - X``), or an
    uncounted one (its whole cost): the least is added. First-flight bonus: a pair aircraft's
    next flight leaves from its position, to a pair place (bonus ``leg - entry``) or elsewhere
    (an uncounted flight: its whole cost). The two bonuses may concern the same flight, so
    only the larger is added. (6) Journeys: in an ordered search pending tasks are processed in
    agenda order, so an aircraft is at the places its tasks need it in that order, ending at
    the base; any such journey costs at least the chain of cheapest leg sequences (each leg of
    a flight at least its radars-only cost). In an ordered search every future ``fly_to``
    comes from a pending ``Goto``/``fly_to`` or a pending compound task at that place, so the
    first flight into a SAM place is made by the aircraft of its first demand in agenda order
    when that demand is a pair: its leg in meets the SAM. ``B2`` counts a journey only for
    aircraft none of whose flights ``S`` counts (pair aircraft; airborne aircraft in no
    remaining set), so it and ``S`` count disjoint flights; it replaces ``B1`` entirely (``max``).
    No task bound of the domain counts ``fly_to``, ``take_off`` or ``ReturnAll``'s returns
    (``Reconnoitre``'s bound holds no entry flight), so adding this bound to the others keeps
    the search's bound admissible. Tested on nodes of the 5-aircraft search against exhaustive
    searches of their subtrees (``tests/planner/test_planner_flight_bound.py``).
    """
    last = _LAST_FLIGHT_DATA
    if last and last[0] is view.schema:
        data = last[1]
    else:
        data = _flight_data(view)
        _LAST_FLIGHT_DATA[:] = [view.schema, data]
    try:
        return _flight_bound_from(view.facts, data, agenda, ordered)
    except KeyError:  # a fact missing from the dynamic dict (a default): read through the view
        return _flight_bound_from(_ViewFacts(view), data, agenda, ordered)


def _flight_bound_from(facts, data: "_FlightData", agenda, ordered: bool) -> float:
    """:func:`_flight_bound` on the dynamic facts (static ones come from ``data``)."""
    base = data.base
    aircraft = data.aircraft
    position: dict[str, str] = {}
    airborne: dict[str, bool] = {}
    occupied: dict[str, set[str]] = {}
    lost = []
    for a, key_position, key_airborne, key_status in data.keys:
        at = position[a] = facts[key_position]
        airborne[a] = facts[key_airborne]
        if facts[key_status] != "ok":
            lost.append(a)
        if at in occupied:
            occupied[at].add(a)
        else:
            occupied[at] = {a}
    ok = data.everyone.difference(lost) if lost else data.everyone
    memo: dict[object, frozenset[str]] = {}

    def demands_of(target: str, stages: str, out: list) -> None:
        """Append the aircraft sets of ``target``'s open stages among ``stages``."""
        if "i" in stages and not facts[(target, "identified")]:
            out.append(eo_ok)
        if "a" in stages and not facts[(target, "destroyed")]:
            needed = data.needed[target]
            strikers = memo.get(needed)
            if strikers is None:
                strikers = memo[needed] = frozenset([a for a in ok if facts[(a, "missiles")] >= needed])
            out.append(strikers)
            place = data.target_place[target]
            if facts[(place, "defended")] and not facts[(place, "jammed")]:
                jammers = memo.get("jam")
                if jammers is None:
                    jammers = memo["jam"] = frozenset(
                        [a for a in ok if a in data.ew_pod or facts[(a, "arm_missiles")] >= 1]
                    )
                out.append(jammers)
        if "s" in stages and not facts[(target, "assessed")]:
            out.append(eo_ok)

    eo_ok = data.eo & ok if lost else data.eo
    wide_ok = data.wide_area & ok if lost else data.wide_area
    pairs: dict[str, set[str]] = {}
    sets: dict[str, list[frozenset[str]]] = {}
    return_pending = False  # ReturnAll pending and the agenda processed in order
    return_all = False  # ReturnAll pending
    sets_after_return = False  # a task after ReturnAll in the agenda (never, in HUT)
    before_return: set[str] = set()  # pair aircraft of tasks ahead of a pending ReturnAll
    visits: dict[str, list[str]] = {}  # per aircraft: the places tasks need it at, in agenda order
    first_source: dict[str, str | None] = {}  # per place: the aircraft of its first demand, if one
    needs_aircraft, target_stages = _NEEDS_AIRCRAFT, _TARGET_STAGES
    for pending in agenda:
        name, args = pending.name, pending.args
        needs = needs_aircraft.get(name)
        if needs is not None:
            indices, where, is_target = needs
            place = data.target_place[args[where]] if is_target else args[where]
            if place != base:
                if place not in first_source:
                    first_source[place] = args[indices[0]] if len(indices) == 1 else None
                for index in indices:
                    a = args[index]
                    seq = visits.setdefault(a, [])
                    if not seq or seq[-1] != place:
                        seq.append(place)
                    if position[a] != place:
                        pairs.setdefault(place, set()).add(a)
                        if not return_pending:
                            before_return.add(a)
            continue
        if name == "ReturnAll":
            return_all = True
            return_pending = ordered
            continue
        if return_all:
            sets_after_return = True
        if name == "ClearLocation" or name == "Reconnoitre":
            place = args[0]
            first_source.setdefault(place, None)
            out = sets.setdefault(place, [])
            if not facts[(place, "searched")]:
                out.append(wide_ok)
            if name == "ClearLocation":
                for target in data.place_targets[place]:
                    demands_of(target, "ias", out)
            continue
        stages = target_stages.get(name)
        if stages is not None:
            target = args[0]
            place = data.target_place[target]
            first_source.setdefault(place, None)
            demands_of(target, stages, sets.setdefault(place, []))
    entry, entry_own, set_min = data.entry, data.entry_own, data.set_min
    flying: set[str] = set()
    pair_entry = sam_bonus = set_total = 0.0
    remaining: list[frozenset[str]] = []  # sets no aircraft on the spot or pair aircraft meets
    launch_full = False
    for place in pairs.keys() | sets.keys():
        if place == base:
            continue
        flyers = pairs.get(place, ())
        if flyers:
            flying.update(flyers)
            for a in flyers:
                pair_entry += entry[(a, place)]
        here = occupied.get(place, ())
        best_x, best_set = 0.0, None
        for demand in sets.get(place, ()):
            if not demand or (here and not demand.isdisjoint(here)) or (flyers and not demand.isdisjoint(flyers)):
                continue
            key = (demand, place)
            value = set_min.get(key)
            if value is None:
                value = set_min[key] = min(entry[(a, place)] for a in demand)
            if value > best_x:
                best_x, best_set = value, demand
            if not launch_full:
                remaining.append(demand)
        set_total += best_x
        if here or place not in data.defended or not (flyers or best_set is not None):
            continue
        if not facts[(place, "defended")] or facts[(place, "jammed")]:
            continue
        # The first flight into the place meets its SAM active (see the docstring).
        bonus = [entry_own[(a, place)] - entry[(a, place)] for a in flyers]
        if best_set is not None:
            bonus.append(min(entry_own[(a, place)] for a in best_set) - best_x)
        others = [entry_own[(a, place)] for a in ok if a not in flyers]
        if others:
            bonus.append(min(others))
        sam_bonus += max(0.0, min(bonus))
    # The first future flight of a pair aircraft leaves from where it is now.
    first_bonus = 0.0
    leg, first = data.leg, data.first
    stops_of: dict[str, list[str]] = {}
    for place, flyers in pairs.items():
        for a in flyers:
            stops_of.setdefault(a, []).append(place)
    take = home_total = 0.0
    for a, stops in stops_of.items():
        origin = position[a]
        bonus = first[(a, origin)]  # a first flight to no pair place: counted nowhere
        for place in stops:
            value = leg[(a, origin, place)] - entry[(a, place)]
            if value < bonus:
                bonus = value
        if bonus > 0.0:
            first_bonus += bonus
        home = return_pending and a in before_return
        if not airborne[a]:
            take += data.take_off
            if home:
                home_total += data.home[a]
        elif home and origin == base:
            home_total += data.home[a] - data.land  # ReturnAll counts only its landing
    # ReturnAll's share (its landings and flights home, formerly its own dynamic bound):
    # every aircraft airborne now lands, after a flight home unless it is at the base.
    returns = {}
    if return_all:
        for a in ok:
            if airborne[a]:
                returns[a] = data.land + (data.return_floor[a] if position[a] != base else 0.0)
    returns_total = sum(returns.values())
    best = pair_entry + max(sam_bonus, first_bonus) + home_total + returns_total
    if return_pending and len(before_return) == len(stops_of):
        # Whole journeys: every pair aircraft visits its pair places and ends at the base.
        tours = 0.0
        in_sets = frozenset().union(*remaining) if remaining else frozenset()
        path, path_own = data.path, data.path_own
        for a in aircraft:
            stops = visits.get(a) if a in stops_of else None
            if stops is None:
                if not airborne[a] or a not in ok or a in in_sets or position[a] == base:
                    continue
                stops = ()
            cursor = position[a]
            tour = 0.0
            entered: set[str] = set()
            for place in stops:
                if place == cursor:
                    continue
                if (
                    place not in entered and first_source.get(place) == a and place in data.defended
                    and place not in occupied and facts[(place, "defended")] and not facts[(place, "jammed")]
                ):
                    tour += path_own[(a, cursor, place)]  # the first flight in meets the SAM
                else:
                    tour += path[(a, cursor, place)]
                entered.add(place)
                cursor = place
            tour += path[(a, cursor, base)]
            origin = position[a]
            tours += tour + data.land - returns.get(a, 0.0)
        tours += returns_total
        if tours > best:
            best = tours
    # A remaining set of grounded aircraft only: one of them takes off (and, ahead of a pending
    # ReturnAll in an ordered search, lands again after a flight home); none is a pair aircraft.
    launch = 0.0
    for demand in remaining:
        if any(airborne[b] for b in demand):
            continue
        back = return_pending and not sets_after_return
        value = data.take_off + (min(data.home[b] for b in demand) if back else 0.0)
        if value > launch:
            launch = value
    return set_total + take + best + launch



def _identify_bound(view, binding) -> float:
    """The identification of a target still to identify (the ``Identify`` share of
    :func:`_neutralise_bound`)."""
    target = binding["t"]
    if view.get(target, "assessed") or view.get(target, "destroyed") or view.get(target, "identified"):
        return 0.0
    place = view.get(target, "location")
    own_sam = _own_sam_active(view, place, len(view.get(place, "targets")))
    threat = _bound_threat(view, place, own_sam)
    return _min_risk(view) * threat * _costs(view).dwell + _best_failure_cost(view, "identify", threat)


def _attack_bound(view, binding) -> float:
    """The strike on a target still standing, and the jamming or suppression of its SAM (the
    ``Attack`` share of :func:`_neutralise_bound`)."""
    target = binding["t"]
    if view.get(target, "assessed") or view.get(target, "destroyed"):
        return 0.0
    place = view.get(target, "location")
    costs = _costs(view)
    floor = _tables(view).site_floor[place]
    bound = costs.missile * view.get(target, "missiles_needed")
    bound += _min_risk(view) * floor * costs.dwell + _best_failure_cost(view, "strike", floor)
    if view.get(place, "defended"):
        bound += min(1.0, costs.arm_missile)
    return bound


def _assess_bound(view, binding) -> float:
    """The assessment of a target not yet assessed (the ``Assess`` share of
    :func:`_neutralise_bound`)."""
    target = binding["t"]
    if view.get(target, "assessed"):
        return 0.0
    place = view.get(target, "location")
    floor = _tables(view).site_floor[place]
    return _min_risk(view) * floor * 2.0 * _costs(view).dwell + _best_failure_cost(view, "assess", floor)


def _neutralise_bound(view, binding) -> float:
    """Identify (if needed), attack (if the target stands) and assess: the sum of the bounds of
    the three subtasks of ``Engage``, so decomposing ``Neutralise`` keeps the bound."""
    return _assess_bound(view, binding) + _attack_bound(view, binding) + _identify_bound(view, binding)


# Action min costs: the action's own cost at the least threat its place can have (radars only;
# every SAM share removed). Dwell and failure costs grow with the threat, so these are
# admissible, and they read static facts only.


def _floor_failure_cost(view, subtask: str, performer: str, supporters: Sequence[str], place: str) -> float:
    table = view.ia_table
    if table is None:
        return 0.0
    probability = table.success_probability(subtask, performer, supporters, view, _tables(view).site_floor[place])
    return _costs(view).failure_penalty * (1.0 - probability)


def _floor_dwell_cost(view, aircraft: str, place: str, duration: float, factor: float = 1.0) -> float:
    return view.get(aircraft, "risk_weight") * _tables(view).site_floor[place] * duration * factor * _costs(view).dwell


def _search_min_cost(view, binding) -> float:
    scout, place = binding["a"], binding["tl"]
    duration = view.get(place, "search_time")
    return _floor_dwell_cost(view, scout, place, duration) + _floor_failure_cost(view, "search", scout, (), place)


def _escorted_search_min_cost(view, binding) -> float:
    scout, escort, place = binding["scout"], binding["escort"], binding["tl"]
    duration = view.get(place, "search_time")
    factor = _costs(view).escort_factor
    return (
        _floor_dwell_cost(view, scout, place, duration, factor)
        + _floor_dwell_cost(view, escort, place, duration, factor)
        + _floor_failure_cost(view, "search", scout, (escort,), place)
    )


def _identify_min_cost(view, binding) -> float:
    place = _target_place(view, binding)
    return _floor_dwell_cost(view, binding["a"], place, 1.0) + _floor_failure_cost(view, "identify", binding["a"], (), place)


def _confirmed_identify_min_cost(view, binding) -> float:
    place = _target_place(view, binding)
    return _floor_dwell_cost(view, binding["a"], place, 1.0) + _floor_failure_cost(
        view, "identify", binding["a"], (binding["s"],), place
    )


def _strike_min_cost(view, binding) -> float:
    place = _target_place(view, binding)
    return (
        _costs(view).missile * view.get(binding["t"], "missiles_needed")
        + _floor_dwell_cost(view, binding["a"], place, 1.0)
        + _floor_failure_cost(view, "strike", binding["a"], (), place)
    )


def _assess_min_cost(view, binding) -> float:
    place = _target_place(view, binding)
    return _floor_dwell_cost(view, binding["a"], place, 2.0) + _floor_failure_cost(view, "assess", binding["a"], (), place)


def _clear_bound(view, binding) -> float:
    place = binding["tl"]
    return _reconnoitre_bound(view, binding) + sum(
        _neutralise_bound(view, {"t": target}) for target in view.get(place, "targets")
    )


def _return_bound(view, binding) -> float:
    """The flight home and landing. ``ReturnToBase`` tasks are created once every location is
    cleared, so the aircraft are where they start home from, and SAM states can then only get
    worse for the flight (jamming ends as jammers leave): the current state bounds the cost."""
    aircraft = binding["a"]
    if view.get(aircraft, "status") == "lost" or not view.get(aircraft, "airborne"):
        return 0.0
    return _return_cost(view, binding)


def _operational(var: str) -> Eq:
    """Condition: the aircraft bound to ``var`` (a term path without ``?``) is not lost."""
    return Eq(f"?{var}.status", "ok")


def build_domain() -> Domain:
    """Build the HUT domain (types, tasks, methods, actions).

    Returns:
        The domain.
    """
    d = Domain("hut")
    d.entity_type(
        "Location",
        x=static("number"), y=static("number"), area=static("str", default=""),
        search_time=static("number", default=4.0), targets=static_set("Target"),
        searched=dynamic("bool", default=False), defended=dynamic("bool", default=False),
        jammed=dynamic("bool", default=False),
    )
    d.entity_type(
        "Target",
        location=static("Location"), missiles_needed=static("int", default=2),
        detected=dynamic("bool", default=False), identified=dynamic("bool", default=False),
        destroyed=dynamic("bool", default=False), assessed=dynamic("bool", default=False),
    )
    d.entity_type("Formation", scout=static("Aircraft"), escort=static("Aircraft"), members=static_set("Aircraft"))
    d.entity_type(
        "Aircraft", agent=True,
        kind=static("str"), formation=static("Formation", default=None), speed=static("number"),
        fuel_per_km=static("number"), risk_weight=static("number"), sensors=static_set("str"),
        ew_pod=static("bool", default=False),
        position=dynamic("Location"), airborne=dynamic("bool", default=False), status=dynamic("str", default="ok"),
        fuel=dynamic("number"), missiles=dynamic("int", default=0), arm_missiles=dynamic("int", default=0),
        comm_ok=dynamic("bool", default=True), jamming=dynamic("Location", default=None),
    )
    d.entity_type(
        "Mission",
        commander=static("Aircraft"), base=static("Location"), locations=static_set("Location"),
        targets=static_set("Target"), tables=static("any"), costs=static("any"), kinds=static("any"),
        planned=dynamic("bool", default=False),
    )
    d.hint_entity_type("Mission", "Mission")
    ok = _operational
    base = Attr("Mission", "base")
    d.set_agenda_bound(_flight_bound, covers=("fly_to", "take_off"))

    d.add(
        # ---- compound tasks --------------------------------------------------------------
        Task("WholeMission", {}, description="The whole mission"),
        Task("PlanMission", {}, description="Planning stage"),
        Task("ClearLocation", {"tl": "Location"}, lower_bound=_clear_bound),
        Task("Reconnoitre", {"tl": "Location"}, lower_bound=_reconnoitre_bound),
        Task("Neutralise", {"t": "Target"}, lower_bound=_neutralise_bound),
        Task("Identify", {"t": "Target"}, lower_bound=_identify_bound),
        Task("Attack", {"t": "Target"}, lower_bound=_attack_bound),
        Task("Assess", {"t": "Target"}, lower_bound=_assess_bound),
        Task("ReturnAll", {}),  # its landings and flights home are in _flight_bound
        Task("ReturnToBase", {"a": "Aircraft"}, lower_bound=_return_bound),
        Task("Goto", {"a": "Aircraft", "dest": "Location"}),
        # ---- actions ---------------------------------------------------------------------
        Action(
            "plan_mission", {"op": "Aircraft"}, agents=("op",),
            preconditions=[Eq("?op", Attr("Mission", "commander")), Eq(Attr("Mission", "planned"), False)],
            effects=[Assign(Attr("Mission", "planned"), True)],
            cost=0.0, duration=2.0, ia=IAUse("plan_mission", "?op"),
            description="Operator allocates the task locations and approves the plan",
        ),
        Action(
            "take_off", {"a": "Aircraft"}, agents=("a",),
            preconditions=[ok("a"), Eq("?a.airborne", False), Eq("?a.position", base)],
            effects=[Assign("?a.airborne", True)],
            cost=lambda v, b: _costs(v).take_off, min_cost=lambda v, b: _costs(v).take_off, duration=1.0,
        ),
        Action(
            "fly_to", {"a": "Aircraft", "dest": "Location"}, agents=("a",),
            preconditions=[
                ok("a"), Eq("?a.airborne", True), Ne("?a.position", "?dest"),
                AnyOf(Eq("?a.comm_ok", True), Eq("?dest", base)),
                Check("{a} has fuel to reach {dest} and return to base", _has_fuel_for, uses=("a", "dest")),
            ],
            effects=[
                Update("{a} burns the fuel of the leg", _burn_fuel),
                Update("{a} stops jamming when it leaves", _release_jamming),
                Assign("?a.position", "?dest"),
            ],
            cost=_fly_cost, duration=_fly_duration, min_cost=_fly_min_cost,
            description="Fly straight to a place: fuel and threat exposure along the leg",
        ),
        Action(
            "search", {"a": "Aircraft", "tl": "Location"}, agents=("a",),
            preconditions=[ok("a"), Eq("?a.position", "?tl"), In("wide_area", "?a.sensors"), Eq("?tl.searched", False)],
            effects=[Assign("?tl.searched", True), Update("targets at {tl} detected", _mark_detections)],
            cost=_search_cost, min_cost=_search_min_cost, duration=_search_duration, ia=IAUse("search", "?a"),
        ),
        Action(
            "search_escorted", {"scout": "Aircraft", "escort": "Aircraft", "tl": "Location"},
            agents=("scout", "escort"),
            preconditions=[
                ok("scout"), ok("escort"), Eq("?scout.position", "?tl"), Eq("?escort.position", "?tl"),
                In("wide_area", "?scout.sensors"), Eq("?tl.searched", False),
            ],
            effects=[Assign("?tl.searched", True), Update("targets at {tl} detected", _mark_detections)],
            cost=_escorted_search_cost, min_cost=_escorted_search_min_cost, duration=_search_duration,
            ia=IAUse("search", "?scout", ("?escort",)),
            description="Formation search: the scout searches, the escort covers it",
        ),
        Action(
            "identify", {"a": "Aircraft", "t": "Target"}, agents=("a",),
            preconditions=[ok("a"), Eq("?a.position", "?t.location"), Eq("?t.detected", True),
                           In("eo", "?a.sensors"), Eq("?t.identified", False)],
            effects=[Assign("?t.identified", True)],
            cost=_identify_cost, min_cost=_identify_min_cost, duration=1.0, ia=IAUse("identify", "?a"),
        ),
        Action(
            "identify_confirmed", {"a": "Aircraft", "s": "Aircraft", "t": "Target"}, agents=("a", "s"),
            preconditions=[
                ok("a"), ok("s"), Eq("?a.position", "?t.location"), Eq("?t.detected", True),
                In("eo", "?a.sensors"), Eq("?a.comm_ok", True), Eq("?s.comm_ok", True), Eq("?t.identified", False),
            ],
            effects=[Assign("?t.identified", True)],
            cost=_confirmed_identify_cost, min_cost=_confirmed_identify_min_cost, duration=1.0, ia=IAUse("identify", "?a", ("?s",)),
            description="A UAV on station identifies; the MAV operator confirms over the data link",
        ),
        Action(
            "jam", {"j": "Aircraft", "tl": "Location"}, agents=("j",),
            preconditions=[ok("j"), Eq("?j.position", "?tl"), Eq("?j.ew_pod", True), Eq("?tl.defended", True),
                           Eq("?tl.jammed", False)],
            effects=[Assign("?tl.jammed", True), Assign("?j.jamming", "?tl")],
            cost=_jam_cost, min_cost=1.0, duration=1.0, ia=IAUse("jam", "?j"),
        ),
        Action(
            "fire_arm", {"j": "Aircraft", "tl": "Location"}, agents=("j",),
            preconditions=[ok("j"), Eq("?j.position", "?tl"), Ge("?j.arm_missiles", 1), Eq("?tl.defended", True)],
            effects=[Decrease("?j.arm_missiles", 1), Assign("?tl.defended", False), Assign("?tl.jammed", False)],
            cost=_arm_cost, min_cost=lambda v, b: _costs(v).arm_missile, duration=1.0, ia=IAUse("suppress", "?j"),
            description="Anti-radiation missile destroys the SAM radar",
        ),
        Action(
            "strike", {"a": "Aircraft", "t": "Target"}, agents=("a",),
            preconditions=[
                ok("a"), Eq("?a.position", "?t.location"), Eq("?t.identified", True), Eq("?t.destroyed", False),
                Ge("?a.missiles", "?t.missiles_needed"),
                AnyOf(Eq("?t.location.defended", False), Eq("?t.location.jammed", True)),
            ],
            effects=[Decrease("?a.missiles", "?t.missiles_needed"), Assign("?t.destroyed", True)],
            cost=_strike_cost, min_cost=_strike_min_cost, duration=1.0, ia=IAUse("strike", "?a"),
        ),
        Action(
            "assess", {"a": "Aircraft", "t": "Target"}, agents=("a",),
            preconditions=[ok("a"), Eq("?a.position", "?t.location"), Eq("?t.destroyed", True),
                           In("eo", "?a.sensors"), Eq("?t.assessed", False)],
            effects=[Assign("?t.assessed", True)],
            cost=_assess_cost, min_cost=_assess_min_cost, duration=2.0, ia=IAUse("assess", "?a"),
        ),
        Action(
            "return_to_base", {"a": "Aircraft"}, agents=("a",),
            preconditions=[ok("a"), Eq("?a.airborne", True)],
            effects=[
                Update("{a} burns the fuel of the flight home", _burn_fuel_home),
                Update("{a} stops jamming when it leaves", _release_jamming),
                Assign("?a.position", base),
                Assign("?a.airborne", False),
            ],
            cost=_return_cost, duration=_return_duration, min_cost=lambda v, b: _costs(v).land,
            description="Fly straight home and land (allowed on a lost data link)",
        ),
        # ---- methods ---------------------------------------------------------------------
        Method(
            "Mission", "WholeMission",
            goal=[Check("every task location cleared and the team home", _mission_done, uses=())],
            subtasks=[
                Subtask(1, "PlanMission"),
                ForEach(2, "tl", Attr("Mission", "locations"), "ClearLocation", ("?tl",), after=(1,)),
                Subtask(3, "ReturnAll", after=(1,)),
            ],
            description="Plan, clear every task location, bring the team home",
        ),
        Method(
            "Plan", "PlanMission", goal=[Eq(Attr("Mission", "planned"), True)],
            subtasks=[Subtask(1, "plan_mission", Attr("Mission", "commander"))],
        ),
        Method(
            "Clear", "ClearLocation",
            goal=[Check("{tl} searched and its targets assessed", _location_cleared, uses=("tl",))],
            subtasks=[
                Subtask(1, "Reconnoitre", "?tl"),
                ForEach(2, "t", "?tl.targets", "Neutralise", ("?t",), sequential=True, after=(1,)),
            ],
        ),
        Method(
            "FormationRecon", "Reconnoitre",
            goal=[Eq("?tl.searched", True)],
            variables={"f": "Formation"},
            preconditions=[ok("f.scout"), ok("f.escort"), Eq("?f.scout.comm_ok", True), Eq("?f.escort.comm_ok", True)],
            subtasks=[
                Subtask(1, "Goto", "?f.scout", "?tl"),
                Subtask(2, "Goto", "?f.escort", "?tl"),
                Subtask(3, "search_escorted", "?f.scout", "?f.escort", "?tl", after=(1, 2)),
            ],
            ia=[IAUse("search", "?f.scout", ("?f.escort",))],
            description="Both formation members fly in; the UAV_Z searches, the UAV_ZD escorts (multi-agent)",
        ),
        Method(
            "SoloRecon", "Reconnoitre",
            goal=[Eq("?tl.searched", True)],
            variables={"a": "Aircraft"},
            preconditions=[ok("a"), Eq("?a.comm_ok", True), In("wide_area", "?a.sensors")],
            subtasks=[Subtask(1, "Goto", "?a", "?tl"), Subtask(2, "search", "?a", "?tl", after=(1,))],
            ia=[IAUse("search", "?a")],
        ),
        Method(
            "Engage", "Neutralise", goal=[Eq("?t.assessed", True)], ordered=True,
            subtasks=[Subtask(1, "Identify", "?t"), Subtask(2, "Attack", "?t"), Subtask(3, "Assess", "?t")],
        ),
        Method(
            "IdentifyConfirmed", "Identify",
            goal=[Eq("?t.identified", True)],
            variables={"a": "Aircraft", "s": "Aircraft"},
            preconditions=[ok("a"), Eq("?a.position", "?t.location"), Eq("?a.comm_ok", True),
                           ok("s"), Ne("?s", "?a"), Eq("?s.comm_ok", True)],
            subtasks=[Subtask(1, "identify_confirmed", "?a", "?s", "?t")],
            ia=[IAUse("identify", "?a", ("?s",))],
            description="The aircraft on station identifies with the operator's confirmation (multi-agent)",
        ),
        Method(
            "IdentifyAlone", "Identify",
            goal=[Eq("?t.identified", True)],
            variables={"a": "Aircraft"},
            preconditions=[ok("a")],
            subtasks=[Subtask(1, "Goto", "?a", "?t.location"), Subtask(2, "identify", "?a", "?t", after=(1,))],
            ia=[IAUse("identify", "?a")],
        ),
        Method(
            "Strike", "Attack",
            goal=[Eq("?t.destroyed", True)],
            preconditions=[Eq("?t.location.defended", False), ok("a"), Eq("?a.comm_ok", True),
                           Ge("?a.missiles", "?t.missiles_needed")],
            variables={"a": "Aircraft"},
            subtasks=[Subtask(1, "Goto", "?a", "?t.location"), Subtask(2, "strike", "?a", "?t", after=(1,))],
            ia=[IAUse("strike", "?a")],
        ),
        Method(
            "JamAndStrike", "Attack",
            goal=[Eq("?t.destroyed", True)],
            preconditions=[Eq("?t.location.defended", True), ok("j"), Eq("?j.ew_pod", True), ok("a"),
                           Eq("?a.comm_ok", True), Ge("?a.missiles", "?t.missiles_needed")],
            variables={"j": "Aircraft", "a": "Aircraft"},
            subtasks=[
                Subtask(1, "Goto", "?j", "?t.location"),
                Subtask(2, "jam", "?j", "?t.location", after=(1,)),
                Subtask(3, "Goto", "?a", "?t.location"),
                Subtask(4, "strike", "?a", "?t", after=(2, 3)),
            ],
            ia=[IAUse("jam", "?j"), IAUse("strike", "?a")],
            description="The MAV jams the SAM while an armed aircraft strikes (multi-agent)",
        ),
        Method(
            "SuppressAndStrike", "Attack",
            goal=[Eq("?t.destroyed", True)],
            preconditions=[Eq("?t.location.defended", True), ok("j"), Ge("?j.arm_missiles", 1), ok("a"),
                           Eq("?a.comm_ok", True), Ge("?a.missiles", "?t.missiles_needed")],
            variables={"j": "Aircraft", "a": "Aircraft"},
            subtasks=[
                Subtask(1, "Goto", "?j", "?t.location"),
                Subtask(2, "fire_arm", "?j", "?t.location", after=(1,)),
                Subtask(3, "Goto", "?a", "?t.location"),
                Subtask(4, "strike", "?a", "?t", after=(2, 3)),
            ],
            ia=[IAUse("suppress", "?j"), IAUse("strike", "?a")],
            description="The MAV destroys the SAM radar with an anti-radiation missile, then the strike",
        ),
        Method(
            "AssessBy", "Assess",
            goal=[Eq("?t.assessed", True)],
            variables={"a": "Aircraft"},
            preconditions=[ok("a"), Eq("?a.comm_ok", True), In("eo", "?a.sensors")],
            subtasks=[Subtask(1, "Goto", "?a", "?t.location"), Subtask(2, "assess", "?a", "?t", after=(1,))],
            ia=[IAUse("assess", "?a")],
        ),
        Method(
            "AllHome", "ReturnAll",
            goal=[Check("every aircraft landed at base or lost", _team_home, uses=())],
            subtasks=[ForEach(1, "a", "Aircraft", "ReturnToBase", ("?a",))],
        ),
        Method(
            "Home", "ReturnToBase",
            goal=[AnyOf(Eq("?a.status", "lost"), Eq("?a.airborne", False))],
            subtasks=[Subtask(1, "return_to_base", "?a")],
            ia=[IAUse("return_to_base", "?a")],
        ),
        Method("Fly", "Goto", goal=[Eq("?a.position", "?dest"), Eq("?a.airborne", True)],
               preconditions=[Eq("?a.airborne", True)], subtasks=[Subtask(1, "fly_to", "?a", "?dest")]),
        Method("TakeOffAndFly", "Goto", goal=[Eq("?a.position", "?dest"), Eq("?a.airborne", True)],
               preconditions=[Eq("?a.airborne", False)],
               subtasks=[Subtask(1, "take_off", "?a"), Subtask(2, "fly_to", "?a", "?dest", after=(1,))]),
    )
    return d


def _home_leg(view, aircraft: str) -> tuple[str, str] | None:
    position, base = view.get(aircraft, "position"), view.get("Mission", "base")
    return None if position == base else (position, base)


def _return_cost(view, binding) -> float:
    aircraft = binding["a"]
    leg = _home_leg(view, aircraft)
    flight = 0.0 if leg is None else _fly_cost(view, {"a": aircraft, "dest": leg[1]})
    return flight + _costs(view).land


def _return_duration(view, binding) -> float:
    aircraft = binding["a"]
    leg = _home_leg(view, aircraft)
    flight = 0.0 if leg is None else _fly_duration(view, {"a": aircraft, "dest": leg[1]})
    return flight + LANDING_TIME


def _burn_fuel_home(writer, binding) -> None:
    aircraft = binding["a"]
    leg = _home_leg(writer, aircraft)
    if leg is not None:
        writer.set(aircraft, "fuel", writer.get(aircraft, "fuel") - _fuel_needed(writer, aircraft, *leg))


def _burn_fuel(writer, binding) -> None:
    aircraft, dest = binding["a"], binding["dest"]
    origin = writer.get(aircraft, "position")
    writer.set(aircraft, "fuel", writer.get(aircraft, "fuel") - _fuel_needed(writer, aircraft, origin, dest))


# --------------------------------------------------------------------------------------------
# Problem
# --------------------------------------------------------------------------------------------


def build_problem(scenario: HUTScenario | None = None, ia_table: IATable | None = None, domain: Domain | None = None) -> Problem:
    """Build the HUT problem for a scenario.

    Args:
        scenario: The scenario (default: the paper's 5-aircraft mission).
        ia_table: IA table (default :func:`hut_ia_table`).
        domain: Domain to use (default :func:`build_domain`).

    Returns:
        The problem, with ``WholeMission`` as top task, the IA table attached and the
        formations (and extra MAVs) declared interchangeable.
    """
    scenario = scenario or HUTScenario()
    problem = Problem(domain or build_domain(), name=f"hut-{scenario.n_aircraft}")
    places = scenario.locations()
    targets = scenario.targets()
    tables = build_tables(scenario)
    for place in places:
        problem.add(place.name, "Location", x=place.x, y=place.y, area=place.area, search_time=place.search_time,
                    defended=place.name in tables.defended)
    for target in targets:
        problem.add(target.name, "Target", location=target.location, missiles_needed=target.missiles_needed)
        problem.insert(target.location, "targets", target.name)
    team = scenario.aircraft()
    for name, kind_name, _ in team:
        kind = scenario.kinds[kind_name]
        problem.add(
            name, "Aircraft", kind=kind_name, speed=kind.speed, fuel_per_km=kind.fuel_per_km,
            risk_weight=kind.risk_weight, sensors=kind.sensors, ew_pod=kind.ew_pod, position="Base",
            fuel=kind.fuel_capacity, missiles=kind.missiles, arm_missiles=kind.arm_missiles,
        )
    formations: dict[str, list[str]] = {}
    for name, _, formation in team:
        if formation is not None:
            formations.setdefault(formation, []).append(name)
    for formation, members in formations.items():
        scout, escort = members
        problem.add(formation, "Formation", scout=scout, escort=escort, members=members)
        for member in members:
            problem.set(member, "formation", formation)
    problem.add(
        "Mission", "Mission", commander="MAV", base="Base",
        locations=[p.name for p in places[1:]], targets=[t.name for t in targets],
        tables=tables, costs=scenario.costs, kinds=tuple(scenario.kinds.values()),
    )
    problem.set_task("WholeMission")
    problem.ia_table = ia_table if ia_table is not None else hut_ia_table()
    problem.declare_interchangeable([(f, problem_members[0], problem_members[1]) for f, problem_members in formations.items()])
    extra_mavs = [(name,) for name, kind, _ in team if kind == "MAV" and name != "MAV"]
    if len(extra_mavs) >= 2:
        problem.declare_interchangeable(extra_mavs)
    return problem


def hut_social_rules() -> SocialRules:
    """The social rules used for the HUT domain (weights are [design] choices).

    Returns:
        Wasted time 0.2 per step waited, effort balance 2.0 per standard deviation of actions,
        intricacy 0.5 per cross-stream link, and the undesirable sequence ``fly_to`` then
        ``fly_to`` (an aircraft passing through a place without working there), 1.0 each.
    """
    return SocialRules(
        wasted_time=0.2,
        effort_balance=2.0,
        intricacy=0.5,
        undesirable=[UndesirableSequence(("fly_to", "fly_to"), weight=1.0)],
    )


# --------------------------------------------------------------------------------------------
# Events for replanning
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AircraftLost:
    """An aircraft was shot down or crashed: it takes no further part.

    Attributes:
        aircraft: Aircraft name.
    """

    aircraft: str

    def changes(self) -> list[StateChange]:
        """State changes the event makes."""
        return [
            StateChange(self.aircraft, "status", "lost"),
            StateChange(self.aircraft, "airborne", False),
            StateChange(self.aircraft, "missiles", 0),
            StateChange(self.aircraft, "jamming", None),
        ]

    @property
    def lost_agents(self) -> tuple[str, ...]:
        """Agents whose actions in progress do not complete."""
        return (self.aircraft,)

    def describe(self) -> str:
        """One line for summaries."""
        return f"aircraft {self.aircraft} lost"


@dataclass(frozen=True)
class CommFailure:
    """An aircraft lost its data link: it can only fly home (lost-link procedure).

    Attributes:
        aircraft: Aircraft name.
    """

    aircraft: str

    def changes(self) -> list[StateChange]:
        """State changes the event makes."""
        return [StateChange(self.aircraft, "comm_ok", False)]

    @property
    def lost_agents(self) -> tuple[str, ...]:
        """Agents whose actions in progress do not complete (none)."""
        return ()

    def describe(self) -> str:
        """One line for summaries."""
        return f"communication failure on {self.aircraft}"


@dataclass(frozen=True)
class TargetDestroyed:
    """A target turned out to be already destroyed (by another unit); it still needs assessing.

    Attributes:
        target: Target name.
    """

    target: str

    def changes(self) -> list[StateChange]:
        """State changes the event makes."""
        return [
            StateChange(self.target, "detected", True),
            StateChange(self.target, "identified", True),
            StateChange(self.target, "destroyed", True),
        ]

    @property
    def lost_agents(self) -> tuple[str, ...]:
        """Agents whose actions in progress do not complete (none)."""
        return ()

    def describe(self) -> str:
        """One line for summaries."""
        return f"target {self.target} already destroyed"


HUTEvent = AircraftLost | CommFailure | TargetDestroyed


def mission_accomplished(view) -> bool:
    """Whether every target is destroyed and assessed and every location searched.

    Args:
        view: A state view of a HUT problem.

    Returns:
        ``True`` when the mission's goal holds.
    """
    return all(_location_cleared(view, {"tl": tl}) for tl in view.get("Mission", "locations"))


def replan_after(problem: Problem, previous, at_time: float, events: Sequence[HUTEvent], config=None):
    """Replan a HUT mission after events observed at ``at_time``.

    Args:
        problem: The HUT problem.
        previous: The plan being executed (:class:`~planner.plan.Plan`).
        at_time: When the events are observed.
        events: :class:`AircraftLost`, :class:`CommFailure`, :class:`TargetDestroyed` events.
        config: Search configuration (default: the HUT social rules).

    Returns:
        The :class:`~planner.search.PlanningResult` of the new search.
    """
    from planner.replan import replan
    from planner.search import SearchConfig

    changes = [change for event in events for change in event.changes()]
    lost = [agent for event in events for agent in event.lost_agents]
    return replan(problem, previous, at_time, changes, lost, config or SearchConfig(social=hut_social_rules()))
