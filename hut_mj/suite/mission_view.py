"""The mission suite's observation by name: its layout, the units' names, and named views.

Everything above the suite (the runtime, the operators, the console, the policies) reads a
mission observation through these, never by column number, so a column can move in one place.

Layout of one copy's observation (``hut_mj.suite.mission``'s docstring has what each means):

| key | shape | columns |
|---|---|---|
| ``aircraft`` | (aircraft, 9) | ``AIRCRAFT_COLUMNS`` |
| ``units`` | (``UNITS``, 7) | ``UNIT_COLUMNS``; rows ``TARGET_ROWS``, ``SAM_ROWS``, ``RADAR_ROWS``, ``POPUP_ROWS`` |
| ``counters`` | (aircraft, 2) | ``COUNTER_COLUMNS`` |
| ``task_locations`` | (``AREAS``, 2) | x, y |
| ``status`` | (aircraft, 3) | ``STATUS_COLUMNS`` |
| ``launched`` | (aircraft,) | missiles launched this episode |

The rows are a :class:`Layout`, a value: every seeded scenario has ``DEFAULT_LAYOUT`` (whose
rows and names the module constants ``AREAS``, ``UNITS``, ``TARGET_ROWS``, ... and functions
``unit_name``, ``unit_row``, ... give), a scenario file its own (``hut_mj.suite.scenario``),
which every reader takes from the view (``view.layout``) or the task (``Mission.layout``).

Units are named one way everywhere (the log, the operators, the console), by kind and order:
targets, SAM sites, radar stations, pop-up slots. In the default layout the critical targets are
``CT1``, ``CT2`` (rows 0, 1); the SAM site defending task location ``TL<k>`` is ``SAM<k>`` (rows
2-5); the radar station of area k is ``radar<k>`` (rows 6-9); the pop-up SAM slots are ``SAM5``,
``SAM6`` (rows 10, 11), which defend no task location.

    view = MissionView(observation)       # one copy's observation (a mapping of arrays)
    view.aircraft.xy, view.aircraft.alive, view.units.alive[unit_row("CT1")], view.status.link
    view = MissionView(observation, scenario.layout())   # a scenario file's mission
    view.layout.unit_name(row), view.layout.names, view.layout.defending_sam(area)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

#: The paper's team: (name, airframe, formation); ``hut_mj.airframes.TEAM`` without formations.
DEFAULT_AIRCRAFT: tuple[tuple[str, str, str | None], ...] = (
    ("MAV", "mav", None), ("UAVz1", "uav_z", "Formation1"), ("UAVzd1", "uav_zd", "Formation1"),
    ("UAVz2", "uav_z", "Formation2"), ("UAVzd2", "uav_zd", "Formation2"))
#: The ``kind`` column's values.
TARGET, SAM, RADAR = 0, 1, 2


@dataclass(frozen=True)
class Layout:
    """What the rows of a mission observation are: the team, the task locations and the units.

    The seeded scenarios of ``mission/hut`` all have the default layout (``DEFAULT_LAYOUT``: the
    paper's five aircraft, 4 task locations, 2 targets, a SAM site and a radar per area, 2
    pop-up slots); a scenario file (``hut_mj.suite.scenario``) gives its own. Unit rows are
    targets, then SAM sites, then radar stations, then pop-up SAM slots, named by kind and
    order: ``CT1``.., ``SAM1``.. (the pop-up slots continue the SAM numbers), ``radar1``...

    Attributes:
        aircraft: (name, airframe, formation or None) per aircraft, in team order.
        locations: Task locations (``TL1``.., one per enemy area ``A1``..).
        targets: Critical targets.
        sams: SAM sites present from the start.
        radars: Radar stations.
        popups: Pop-up SAM slots (inactive until a ``PopUpSAM`` fills them).
        defends: Per SAM site, the task location (0-based) it defends, or None.
        base: The team's base, (x, y) m.
        decoys: Per target, whether it is a decoy (the suite's truth: the team learns it by
            identifying the target; a decoy is not needed for success and earns nothing).
        target_at: Per target, the task location (0-based) it is on; None: the nearest one
            (the seeded scenarios put every target on its task location's point).
    """

    aircraft: tuple[tuple[str, str, str | None], ...] = DEFAULT_AIRCRAFT
    locations: int = 4
    targets: int = 2
    sams: int = 4
    radars: int = 4
    popups: int = 2
    defends: tuple[int | None, ...] = (0, 1, 2, 3)
    base: tuple[float, float] = (0.0, 0.0)
    decoys: tuple[bool, ...] = (False, False)
    target_at: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        if len(self.decoys) != self.targets:
            raise ValueError(f"decoys needs one entry per target ({self.targets}), got {len(self.decoys)}")
        if len(self.defends) != self.sams:
            raise ValueError(f"defends needs one entry per SAM site ({self.sams}), got {len(self.defends)}")
        taken = [d for d in self.defends if d is not None]
        if len(set(taken)) != len(taken) or any(not 0 <= d < self.locations for d in taken):
            raise ValueError(f"defends {self.defends}: each task location 0..{self.locations - 1} is defended "
                             "by at most one SAM site")

    @property
    def names(self) -> tuple[str, ...]:
        """The aircraft's names, in team order."""
        return tuple(name for name, _, _ in self.aircraft)

    @property
    def airframes(self) -> tuple[str, ...]:
        return tuple(airframe for _, airframe, _ in self.aircraft)

    @property
    def units(self) -> int:
        """Rows of ``units``."""
        return self.targets + self.sams + self.radars + self.popups

    @property
    def target_rows(self) -> tuple[int, ...]:
        return tuple(range(self.targets))

    @property
    def sam_rows(self) -> tuple[int, ...]:
        return tuple(range(self.targets, self.targets + self.sams))

    @property
    def radar_rows(self) -> tuple[int, ...]:
        start = self.targets + self.sams
        return tuple(range(start, start + self.radars))

    @property
    def popup_rows(self) -> tuple[int, ...]:
        return tuple(range(self.units - self.popups, self.units))

    @property
    def kinds(self) -> tuple[int, ...]:
        """The ``kind`` column of every row."""
        return (TARGET,) * self.targets + (SAM,) * self.sams + (RADAR,) * self.radars + (SAM,) * self.popups

    @property
    def place_names(self) -> tuple[str, ...]:
        """The task locations' names, ``TL1``.. in order."""
        return tuple(f"TL{k + 1}" for k in range(self.locations))

    @property
    def target_names(self) -> tuple[str, ...]:
        return tuple(self.unit_name(row) for row in self.target_rows)

    def unit_name(self, row: int) -> str:
        """The name of unit row ``row``."""
        row = int(row)
        if not 0 <= row < self.units:
            raise ValueError(f"unit row {row} does not exist; rows are 0..{self.units - 1}")
        if row < self.targets:
            return f"CT{row + 1}"
        if row < self.targets + self.sams:
            return f"SAM{row - self.targets + 1}"
        if row < self.targets + self.sams + self.radars:
            return f"radar{row - self.targets - self.sams + 1}"
        return f"SAM{row - self.targets - self.radars + 1}"

    @cached_property
    def unit_rows(self) -> dict[str, int]:
        """Every unit's row by name."""
        return {self.unit_name(row): row for row in range(self.units)}

    def unit_row(self, name: str) -> int:
        """The row of the unit called ``name``.

        Raises:
            KeyError: no unit of that name (the message lists them).
        """
        try:
            return self.unit_rows[name]
        except (KeyError, TypeError):
            raise KeyError(f"no unit {name!r}; units: {', '.join(self.unit_rows)}") from None

    def defending_sam(self, area: int) -> int | None:
        """The row of the SAM site that defends the task location of ``area`` (0-based), or None."""
        area = int(area)
        for k, defended in enumerate(self.defends):
            if defended == area:
                return self.targets + k
        return None

    def is_target(self, row: int) -> bool:
        return 0 <= int(row) < self.targets

    @property
    def critical_rows(self) -> tuple[int, ...]:
        """The rows of the critical targets (the targets that are not decoys)."""
        return tuple(row for row in self.target_rows if not self.decoys[row])

    def formation_of(self) -> dict[str, str | None]:
        """Each aircraft's formation (None for none)."""
        return {name: formation for name, _, formation in self.aircraft}

    def scouts(self) -> dict[str, str | None]:
        """Each escort's scout: the ``uav_z`` of a ``uav_zd``'s formation (None for the others)."""
        out: dict[str, str | None] = {}
        for name, airframe, formation in self.aircraft:
            out[name] = None
            if airframe == "uav_zd" and formation is not None:
                out[name] = next((a for a, f, g in self.aircraft if g == formation and f == "uav_z"), None)
        return out

    @property
    def formations(self) -> tuple[str, ...]:
        """The formations' names, sorted."""
        return tuple(sorted({f for _, _, f in self.aircraft if f is not None}))

    @property
    def reportable(self) -> tuple[str, ...]:
        """The names of the emitters (SAM sites, radar stations, pop-up slots), in row order."""
        return tuple(self.unit_name(row) for row in self.sam_rows + self.radar_rows + self.popup_rows)

    def seeded_enemy(self) -> bool:
        """Whether the task locations and the units' rows are the seeded scenarios' (any team:
        ``hut scenario new --formations F``), which the team's picture can read."""
        from dataclasses import replace

        return replace(self, aircraft=DEFAULT_AIRCRAFT, target_at=None) == DEFAULT_LAYOUT

    def fits(self, observation: Mapping[str, np.ndarray]) -> bool:
        """Whether ``observation``'s arrays have this layout's shapes."""
        return (np.shape(observation["units"])[0] == self.units
                and np.shape(observation["aircraft"])[0] == len(self.aircraft)
                and np.shape(observation["task_locations"])[0] == self.locations)


#: The layout of every seeded scenario of ``mission/hut``.
DEFAULT_LAYOUT = Layout()

# The default layout's rows and names as module constants (every seeded scenario's).
#: Enemy areas (one task location each).
AREAS = DEFAULT_LAYOUT.locations
#: Extra SAM rows of ``units``, inactive until a ``PopUpSAM`` event fills them.
POPUP_SLOTS = DEFAULT_LAYOUT.popups
#: Rows of ``units``: 2 targets, a SAM and a radar per area, the pop-up slots.
UNITS = DEFAULT_LAYOUT.units
TARGET_ROWS = DEFAULT_LAYOUT.target_rows
SAM_ROWS = DEFAULT_LAYOUT.sam_rows
RADAR_ROWS = DEFAULT_LAYOUT.radar_rows
POPUP_ROWS = DEFAULT_LAYOUT.popup_rows

AIRCRAFT_COLUMNS = ("x", "y", "altitude", "course", "airspeed", "roll", "alive", "missiles", "threat")
UNIT_COLUMNS = ("x", "y", "kind", "alive", "hits", "radar_range", "active")
STATUS_COLUMNS = ("link", "max_speed", "damaged")
COUNTER_COLUMNS = ("radar", "sam")

#: Column index by name, per observation key.
AIRCRAFT = {name: k for k, name in enumerate(AIRCRAFT_COLUMNS)}
UNIT = {name: k for k, name in enumerate(UNIT_COLUMNS)}
STATUS = {name: k for k, name in enumerate(STATUS_COLUMNS)}
COUNTER = {name: k for k, name in enumerate(COUNTER_COLUMNS)}


def unit_name(row: int) -> str:
    """The name of unit row ``row`` of the default layout (see the module docstring)."""
    return DEFAULT_LAYOUT.unit_name(row)


#: Every unit's row by name (the default layout).
UNIT_ROWS: dict[str, int] = dict(DEFAULT_LAYOUT.unit_rows)
#: The critical targets' names (``CT1``, ``CT2``), in row order.
TARGET_NAMES: tuple[str, ...] = DEFAULT_LAYOUT.target_names


def unit_row(name: str) -> int:
    """The row of the unit called ``name`` (the default layout).

    Raises:
        KeyError: no unit of that name (the message lists them).
    """
    return DEFAULT_LAYOUT.unit_row(name)


def defending_sam(area: int) -> int:
    """The row of the SAM site that defends the task location of ``area`` (0-based; the default
    layout)."""
    return SAM_ROWS[int(area)]


def is_target(row: int) -> bool:
    return int(row) in TARGET_ROWS


@dataclass(frozen=True)
class AircraftRows:
    """One copy's ``aircraft`` observation, by column (arrays over the aircraft, team order)."""

    array: np.ndarray

    def __len__(self) -> int:
        return len(self.array)

    @property
    def xy(self) -> np.ndarray:
        return self.array[:, :2]

    @property
    def xyz(self) -> np.ndarray:
        """x, y, altitude."""
        return self.array[:, :3]

    @property
    def x(self) -> np.ndarray:
        return self.array[:, 0]

    @property
    def y(self) -> np.ndarray:
        return self.array[:, 1]

    @property
    def altitude(self) -> np.ndarray:
        return self.array[:, 2]

    @property
    def course(self) -> np.ndarray:
        return self.array[:, 3]

    @property
    def airspeed(self) -> np.ndarray:
        return self.array[:, 4]

    @property
    def roll(self) -> np.ndarray:
        return self.array[:, 5]

    @cached_property
    def alive(self) -> np.ndarray:
        """bool per aircraft."""
        return self.array[:, 6] > 0.5

    @cached_property
    def missiles(self) -> np.ndarray:
        """int per aircraft."""
        return self.array[:, 7].astype(int)

    @property
    def threat(self) -> np.ndarray:
        """Combined SAM threat Ts at each aircraft."""
        return self.array[:, 8]

    def position(self, i: int) -> tuple[float, float]:
        """(x, y) of aircraft ``i`` as floats."""
        return float(self.array[i, 0]), float(self.array[i, 1])


@dataclass(frozen=True)
class UnitRows:
    """One copy's ``units`` observation, by column (arrays over the unit rows)."""

    array: np.ndarray

    def __len__(self) -> int:
        return len(self.array)

    @property
    def xy(self) -> np.ndarray:
        return self.array[:, :2]

    @property
    def kind(self) -> np.ndarray:
        return self.array[:, 2]

    @cached_property
    def alive(self) -> np.ndarray:
        """bool per row (an inactive pop-up slot is not alive)."""
        return self.array[:, 3] > 0.5

    @property
    def hits(self) -> np.ndarray:
        return self.array[:, 4]

    @property
    def radar_range(self) -> np.ndarray:
        return self.array[:, 5]

    @cached_property
    def active(self) -> np.ndarray:
        """bool per row: the unit exists (a pop-up slot is inactive until its SAM appears)."""
        return self.array[:, 6] > 0.5

    def position(self, row: int) -> tuple[float, float]:
        """(x, y) of unit ``row`` as floats."""
        return float(self.array[row, 0]), float(self.array[row, 1])


@dataclass(frozen=True)
class StatusRows:
    """One copy's ``status`` observation, by column."""

    array: np.ndarray

    @cached_property
    def link(self) -> np.ndarray:
        """bool per aircraft: its data link is up."""
        return self.array[:, 0] > 0.5

    @property
    def max_speed(self) -> np.ndarray:
        """Maximum speed now, m/s (lower after damage)."""
        return self.array[:, 1]

    @cached_property
    def damaged(self) -> np.ndarray:
        """bool per aircraft."""
        return self.array[:, 2] > 0.5


class MissionView:
    """Named views of one copy's mission observation.

    Args:
        observation: The observation (a mapping with ``aircraft``, ``units``, ``task_locations``,
            and ``counters`` and ``status`` when present), or a view (returned as it is, or with
            ``layout`` when one is given).
        layout: What its rows are: a scenario's own (``hut_mj.suite.scenario.Scenario.layout``);
            left out, ``DEFAULT_LAYOUT`` (every seeded scenario's) when the arrays have its
            shapes.

    Attributes:
        observation: The arrays, as ``numpy`` arrays.
        layout: The :class:`Layout`.
        aircraft: :class:`AircraftRows`.
        units: :class:`UnitRows`.
        status: :class:`StatusRows`, or ``None`` when the observation has no ``status``.
        counters: (aircraft, 2) radar- and SAM-zone entries, or ``None``.
        task_locations: (locations, 2) m.
        launched: (aircraft,) int missiles each has launched this episode, or ``None``.

    Raises:
        ValueError: arrays whose shapes are not the layout's (the message says to pass the
            scenario's layout).
    """

    __slots__ = ("observation", "_layout", "aircraft", "units", "status", "counters", "task_locations", "launched")

    def __new__(cls, observation, layout: Layout | None = None):
        if isinstance(observation, MissionView) and (layout is None or layout == observation._layout):
            return observation
        return super().__new__(cls)

    def __init__(self, observation: Mapping[str, np.ndarray] | MissionView, layout: Layout | None = None):
        if observation is self:
            return
        if isinstance(observation, MissionView):
            observation = observation.observation
        obs = {k: np.asarray(v) for k, v in observation.items()}
        if layout is not None and not layout.fits(obs):
            raise ValueError(f"the observation has {np.shape(obs['aircraft'])[0]} aircraft, "
                             f"{np.shape(obs['units'])[0]} unit rows and {np.shape(obs['task_locations'])[0]} task "
                             f"locations, but the layout has {len(layout.aircraft)}, {layout.units} and "
                             f"{layout.locations}; pass the scenario's layout: MissionView(observation, "
                             "scenario.layout())")
        if layout is None and DEFAULT_LAYOUT.fits(obs):
            layout = DEFAULT_LAYOUT
        self.observation = obs
        self._layout = layout
        self.aircraft = AircraftRows(obs["aircraft"])
        self.units = UnitRows(obs["units"])
        status = obs.get("status")
        self.status = None if status is None else StatusRows(status)
        self.counters = obs.get("counters")
        self.task_locations = obs["task_locations"]
        launched = obs.get("launched")
        self.launched = None if launched is None else launched.astype(int)

    @property
    def layout(self) -> Layout:
        """What the rows are (the default layout's when the arrays have its shapes).

        Raises:
            ValueError: a view of an observation of another layout made without it.
        """
        if self._layout is None:
            raise ValueError("this view's observation is not of the default layout and was made without one; "
                             "pass the scenario's layout: MissionView(observation, scenario.layout())")
        return self._layout

    def __getitem__(self, key: str) -> np.ndarray:
        return self.observation[key]

    def get(self, key: str, default=None):
        return self.observation.get(key, default)

    def link(self, i: int) -> bool:
        """Aircraft ``i``'s data link is up (always, without a ``status``)."""
        return True if self.status is None else bool(self.status.link[i])
