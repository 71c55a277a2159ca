"""Fly missions: the executor's orders turned into setpoints, on one dm_control environment or on
``BatchedEnv`` copies, and the outcome of each.

``fly(seed, ...)`` flies one mission on ``hut_mj.suite.load("mission", "hut")``; ``fly_batch(
seeds, ...)`` flies one mission per seed as the copies of one ``BatchedEnv``. Each copy has its
own :class:`~hut_mj.mission.executor.MissionRun` and its own steering (router, loiter,
formation follower), called for that copy alone, so a copy of the batch gives exactly the
mission the single environment gives for its seed (``tests/test_mission.py``).

Every aircraft flies at its own fixed altitude (its start altitude, the seeded scenarios' the
suite's ``BASE_ALTITUDE``: collision-free, as the paper's followers are) and at the transit speed,
capped by damage. ``scenario=`` flies a scenario file's world and team instead of the seeded one
(``hut_mj.suite.scenario``), any team size.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

import hut_mj
from hut_mj import situation, suite
from hut_mj.mission.executor import (
    ARRIVAL_RADIUS,
    Message,
    MissionConfig,
    MissionRun,
    Order,
)
from hut_mj.mission.steer import (
    ROUTERS,
    Formation,
    FormationRequest,
    Kinematics,
    Loiter,
    LoiterRequest,
    Router,
    RouteRequest,
    follower_names,
)
from hut_mj.mission.world import TRANSIT_SPEED, team_of
from hut_mj.suite import events as suite_events
from hut_mj.suite import mission as mission_suite
from hut_mj.suite.batched import BatchedEnv
from hut_mj.stopping import Interrupted, StopRequest
from hut_mj.suite.mission_view import DEFAULT_LAYOUT, Layout, MissionView
from hut_mj.suite.scenario import Scenario, scenario_text
from planner.arbiter import MODES

_NO_THREATS = situation.Units(np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0))


def check_config(config: MissionConfig, time_limit: float | None = None) -> MissionConfig:
    """``config`` checked before anything flies.

    Args:
        config: The configuration.
        time_limit: The mission's length, s (default: the mission suite's): the veto window
            must be shorter (a longer one makes every announcement wait past the end).

    Raises:
        ValueError: an unknown router or follower (the message lists the valid ones), a node
            bound under 1, an unknown mode, a veto window that is not a finite number of seconds
            in [0, the mission's length); each message names its flag.
    """
    if config.router not in ROUTERS:
        raise ValueError(f"unknown router {config.router!r}; choose one of {', '.join(ROUTERS)} (--router)")
    names = follower_names()
    if not isinstance(config.follower, str) or (config.follower not in names and not config.follower.endswith(".pt")):
        raise ValueError(f"unknown follower {config.follower!r}; choose one of {', '.join(names)} "
                         "or a CACER/DDPG checkpoint (*.pt) (--follower)")
    for name in ("plan_nodes", "replan_nodes"):
        value = getattr(config, name)
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} (--{name.replace('_', '-')}) must be an integer >= 1, got {value!r}")
    if config.mode not in MODES:
        raise ValueError(f"unknown mode {config.mode!r}; choose one of {', '.join(MODES)} (--mode)")
    from hut_mj.mission.allocation import check_allocator

    check_allocator(config.allocator)
    limit = mission_suite.Mission.time_limit if time_limit is None else float(time_limit)
    window = config.veto_window
    if isinstance(window, bool) or not isinstance(window, (int, float)) or not (math.isfinite(window) and
                                                                                 0 <= window < limit):
        raise ValueError(f"the veto window (--veto-window) must be a number of seconds >= 0 and below the mission's "
                         f"length ({limit:g} s), got {window!r}: a window that long makes every announcement wait "
                         "past the mission's end")
    from hut_mj.mission.executor import EVALUATED

    unknown = [kind for kind in config.evaluate if kind not in EVALUATED]
    if not isinstance(config.evaluate, tuple) or unknown:
        raise ValueError(f"evaluate names what the team evaluates: a tuple of {', '.join(EVALUATED)}; "
                         f"got {config.evaluate!r}")
    return config


def _evaluator(config: MissionConfig, world, copy: int, steering, seed: int, scenario: Scenario | None = None):
    """The evaluator of a mission that evaluates anything (``MissionConfig.evaluate``), or None."""
    if not config.evaluate:
        return None
    from hut_mj.mission.whatif import Evaluator, WhatIf

    key = (config.projection, None if scenario is None else scenario_text(scenario))
    whatif = _WHATIF.pop(key, None)
    if whatif is None:
        whatif = WhatIf(config.projection, scenario)
    _WHATIF[key] = whatif  # the most recently used last
    while len(_WHATIF) > _WHATIF_KEPT:  # a scenario per mission (a team-size sweep) must not pile up batches
        _WHATIF.pop(next(iter(_WHATIF)))
    return Evaluator(whatif, world, copy, steering, seed)


def _allocator(config: MissionConfig):
    """The weapon allocator of a mission (``MissionConfig.allocator``), or None (the planner's)."""
    from hut_mj.mission.allocation import make_allocator

    return make_allocator(config.allocator)


#: One ``WhatIf`` (its batch reused) per projection configuration and scenario, in this process:
#: the ``_WHATIF_KEPT`` most recently used.
_WHATIF: dict = {}
_WHATIF_KEPT = 4


#: [design] A* routes weigh threat by the planner's risk weight of the aircraft's kind (MAV 4,
#: UAV_Z 1, UAV_ZD 1.2) times A*'s default 20 per unit of Ts: losing the MAV fails the mission.
ROUTE_THREAT_WEIGHT = 20.0


class Steering:
    """One copy's steering: the orders of a decision into setpoints (roll, speed, altitude,
    fire) of the mission suite's action.

    Args:
        config: The router and follower to use.
        scenario: The mission's scenario (its team and altitudes), or None for the seeded ones.
    """

    def __init__(self, config: MissionConfig, scenario: Scenario | None = None):
        from planner.hut import DEFAULT_KINDS

        self.layout = DEFAULT_LAYOUT if scenario is None else scenario.layout()
        self.airframes = self.layout.airframes
        self.speeds = np.array([TRANSIT_SPEED[airframe] for airframe in self.airframes])  # transit, per aircraft
        self.envelopes = [hut_mj.find_aircraft(hut_mj.load_airframe(airframe)).envelope for airframe in self.airframes]
        self.altitudes = _altitudes(scenario)
        weights = [ROUTE_THREAT_WEIGHT * DEFAULT_KINDS[kind].risk_weight for _, kind, _ in team_of(self.layout)]
        routers: dict[float, Router] = {}
        for weight in weights:
            if weight not in routers:
                routers[weight] = Router(config.router, threat_weight=weight)
        self.routers = [routers[w] for w in weights]  # per aircraft (one router per weight)
        # operators' gotos and vetoed path changes fly straight: A* on a map without threats,
        # steered with its 30 deg of bank
        self.direct = Router("astar")
        self.loiter = Loiter()
        self.formation = Formation(config.follower)

    def fork(self) -> "Steering":
        """A steering that goes on from this one's memory (its routers' legs, its formation)."""
        other = Steering.__new__(Steering)
        routers = {id(r): r.fork() for r in self.routers}
        other.routers = [routers[id(r)] for r in self.routers]
        other.direct, other.loiter, other.formation = self.direct.fork(), self.loiter, self.formation.fork()
        other.layout, other.airframes, other.altitudes = self.layout, self.airframes, self.altitudes
        other.speeds, other.envelopes = self.speeds, self.envelopes
        return other

    def action(self, orders: Sequence[Order], observation) -> np.ndarray:
        """The (20,) mission action of one copy's orders.

        Args:
            orders: One order per aircraft (``MissionRun.step``).
            observation: The copy's observation the orders were given on.

        Returns:
            Per aircraft (roll rad, speed m/s, altitude m, fire).
        """
        view = MissionView(observation, self.layout)
        aircraft = view.aircraft.array
        count = len(self.airframes)
        cap = view.status.max_speed if view.status is not None else np.full(count, np.inf)
        units = mission_suite.units_from_observation(view.units.array)
        roll = np.zeros(count)
        speed = np.minimum(self.speeds, cap)
        kinematics = [Kinematics.from_row(row) for row in aircraft]
        routes: dict[int, list] = {}
        loiters, follows, manual = [], [], []
        for i, order in enumerate(orders):
            if order.mode in ("route", "direct"):
                router = self.routers[i] if order.mode == "route" else self.direct
                wanted = float(speed[i])  # its transit speed, capped by damage
                known = _NO_THREATS if order.mode == "direct" else units if order.threats is None else order.threats
                routes.setdefault(id(router), []).append((i, RouteRequest(
                    order.key, kinematics[i], order.start, order.point, known, self.airframes[i], wanted)))
            elif order.mode == "loiter":
                loiters.append((i, LoiterRequest(kinematics[i], order.point, speed=float(speed[i]),
                                                 airframe=self.airframes[i])))
            elif order.mode == "follow":
                follows.append((i, order))
            elif order.mode == "manual":
                manual.append((i, order.setpoints))
        every_router = {id(r): r for r in self.routers + [self.direct]}
        calls_of = [(calls, every_router[key]) for key, calls in routes.items()]
        for router in every_router.values():
            if id(router) not in routes:
                router([])  # no leg this decision: it forgets its legs, as for any missing key
        for calls, steer in calls_of + [(loiters, self.loiter)]:
            if calls:
                out = steer([request for _, request in calls])
                for (i, _), r, s in zip(calls, out.roll, out.speed):
                    roll[i], speed[i] = r, s
        if follows:
            requests = [FormationRequest(order.key, kinematics[order.leader], kinematics[i], float(roll[order.leader]),
                                         self.airframes[i]) for i, order in follows]
            out = self.formation(requests)
            for (i, _), r, s in zip(follows, out.roll, out.speed):
                roll[i], speed[i] = r, min(s, cap[i])
        altitude = list(self.altitudes)
        for i, (r, v, h) in manual:  # the pilot's hand: what it leaves alone, the autopilot holds
            envelope = self.envelopes[i]
            roll[i] = 0.0 if r is None else r
            speed[i] = min(cap[i], float(np.clip(self.speeds[i] if v is None else v, envelope.speed_min,
                                                 envelope.speed_max)))
            altitude[i] = altitude[i] if h is None else h
        fire = [order.fire for order in orders]
        return np.array([[roll[i], speed[i], altitude[i], fire[i]] for i in range(count)]).reshape(-1)


def _altitudes(scenario: Scenario | None) -> tuple[float, ...]:
    """Each aircraft's fixed altitude (its start altitude: collision-free)."""
    return mission_suite.BASE_ALTITUDE if scenario is None else scenario.altitudes()


def neutral_action(scenario: Scenario | None = None) -> np.ndarray:
    """Wings level at the transit speed, no fire (for copies whose mission is over)."""
    airframes = (DEFAULT_LAYOUT if scenario is None else scenario.layout()).airframes
    return np.array([[0.0, TRANSIT_SPEED[f], a, -1] for f, a in zip(airframes, _altitudes(scenario))],
                    float).reshape(-1)


@dataclass
class MissionResult:
    """The outcome of one mission.

    Attributes:
        seed: The scenario seed (with a scenario file: the seed of its dice).
        events: The events of the mission (as ``hut_mj.suite.events.events_to_dicts``).
        success: Every critical target destroyed (both, in the seeded scenarios) and every MAV
            alive.
        end: ``success``, ``MAV lost``, ``all lost``, ``time limit``, ``no plan`` (the team
            flew home: nothing more could be planned) or ``stopped`` (``fly(..., until=...)``).
        mission_time: Mission time when it ended, s.
        missiles_fired: Missiles the team launched (the suite's count, ``launched``: the same
            for every way of flying a mission).
        lost: Aircraft lost.
        zone_entries: Per aircraft, radar-zone and SAM-zone entries.
        targets_destroyed: Critical targets destroyed.
        replans: Replans made.
        planning_seconds: Wall-clock time of the first plan.
        replan_seconds: Wall-clock time of each replan.
        run: The executor (log, plans, actions as they ran); ``None`` for the heuristic.
        tracks: (T + 1, aircraft, 3) x, y, altitude of every aircraft at every decision.
        alive: (T + 1, aircraft) whether each aircraft was alive.
        units, task_locations: The scenario's units (at the end) and task locations.
        mode: The mode the mission started in (an operator may have switched it).
        vetoes: Proposals the operator vetoed.
        alerts: Threat alerts the UAVs gave.
        commands: Operator commands the arbiter took.
        security: (T, aircraft) every aircraft's security state at every decision
            (``hut_mj.mission.security``).
        security_min: Per aircraft, its lowest security state.
        arbitration: What the arbiter decided (:func:`arbitration`).
        layout: The mission's rows and team (``hut_mj.suite.mission_view.Layout``).
        scenario: The scenario file's world flown, or None (the seeded scenario ``seed``).
        targets: Critical targets.
        time_limit: The mission's time limit, s.
    """

    seed: int
    events: list[dict[str, Any]]
    success: bool
    end: str
    mission_time: float
    missiles_fired: int
    lost: list[str]
    zone_entries: dict[str, dict[str, int]]
    targets_destroyed: int
    replans: int
    planning_seconds: float
    replan_seconds: list[float]
    run: MissionRun | None = field(repr=False)
    tracks: np.ndarray = field(repr=False)
    alive: np.ndarray = field(repr=False)
    units: np.ndarray = field(repr=False)
    task_locations: np.ndarray = field(repr=False)
    mode: str = "autonomous"
    vetoes: int = 0
    alerts: int = 0
    commands: int = 0
    security: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)), repr=False)
    security_min: dict[str, float] = field(default_factory=dict)
    arbitration: dict[str, float] = field(default_factory=dict)
    layout: Layout = field(default=DEFAULT_LAYOUT, repr=False)
    scenario: Scenario | None = field(default=None, repr=False)
    targets: int = 2
    time_limit: float = mission_suite.Mission.time_limit

    @property
    def names(self) -> tuple[str, ...]:
        """The aircraft, in team order."""
        return self.layout.names

    @property
    def manned(self) -> tuple[str, ...]:
        """The MAVs (manned: losing one fails the mission)."""
        return tuple(n for n, airframe in zip(self.layout.names, self.layout.airframes) if airframe == "mav")

    @property
    def planned(self) -> bool:
        """Flown by the plan executor (not by a policy such as the scripted heuristic)."""
        return self.run is not None

    def to_dict(self, log: bool = True) -> dict[str, Any]:
        """JSON-ready figures (and the message log)."""
        out = {
            "seed": self.seed, "success": self.success, "end": self.end, "mission_time": self.mission_time,
            "missiles_fired": self.missiles_fired, "lost": self.lost, "zone_entries": self.zone_entries,
            "targets_destroyed": self.targets_destroyed, "replans": self.replans,
            "planning_seconds": self.planning_seconds, "replan_seconds": self.replan_seconds,
            "events": self.events,
        }
        if self.run is None:
            return out
        out.update(mode=self.mode, vetoes=self.vetoes, alerts=self.alerts, commands=self.commands,
                   arbitration=self.arbitration, security_min=self.security_min,
                   security_mean={n: float(self.security[:, i].mean()) for i, n in enumerate(self.names)}
                   if len(self.security) else {})
        out["plans"] = [{"time": p.time, "trigger": p.trigger, "seconds": p.seconds, "error": p.error,
                         "nodes": None if p.result is None else p.result.stats.nodes_expanded,
                         "optimal": None if p.result is None else p.result.optimal,
                         "makespan": None if p.plan is None else p.plan.makespan,
                         "cost": None if p.plan is None else p.plan.cost.total} for p in self.run.plans]
        if log:
            out["log"] = [m.to_dict() for m in self.run.log]
        return out


def _outcome(run: MissionRun | None, first, last, time: float, terminal: bool, seed: int, schedule,
             tracks: list[np.ndarray], alive: list[np.ndarray], stopped: bool = False,
             scenario: Scenario | None = None) -> MissionResult:
    """The result of a mission (``run`` None: flown by a policy without an executor, the
    scripted heuristic); an executor has read the last observation (``MissionRun.finish``)."""
    layout = DEFAULT_LAYOUT if scenario is None else scenario.layout()
    names = layout.names
    view = MissionView(last, layout)
    units = view.units.array
    critical = list(layout.critical_rows)
    targets_down = int(np.sum(~view.units.alive[critical]))
    manned = [i for i, airframe in enumerate(layout.airframes) if airframe == "mav"]
    mav_alive = bool(view.aircraft.alive[manned].all())
    success = targets_down == len(critical) and mav_alive
    if success:
        end = "success"
    elif not mav_alive:
        end = "MAV lost"
    elif terminal and not view.aircraft.alive.any():
        end = "all lost"
    elif run is not None and run.no_plan:
        end = "no plan"
    elif stopped:
        end = "stopped"
    else:
        end = "time limit"
    counters = np.asarray(last["counters"])
    result = MissionResult(
        seed=seed, events=suite_events.events_to_dicts(schedule), success=bool(success), end=end,
        mission_time=float(time), missiles_fired=int(view.launched.sum()),
        lost=[n for i, n in enumerate(names) if not view.aircraft.alive[i]],
        zone_entries={n: {"radar": int(counters[i, 0]), "sam": int(counters[i, 1])} for i, n in enumerate(names)},
        targets_destroyed=targets_down, replans=len(run.replans) if run is not None else 0,
        planning_seconds=run.plans[0].seconds if run is not None and run.plans else 0.0,
        replan_seconds=[p.seconds for p in run.replans] if run is not None else [], run=run,
        tracks=np.array(tracks), alive=np.array(alive), units=units.copy(),
        task_locations=np.asarray(first["task_locations"]).copy(), layout=layout, scenario=scenario,
        targets=len(critical),
        time_limit=mission_suite.Mission.time_limit if scenario is None else float(scenario.time_limit))
    if run is not None:
        _, scores = run.security.series()
        result.mode = run.config.mode
        result.vetoes = sum(1 for d in run.arbiter.log if d.subject == "proposal" and d.outcome == "vetoed")
        result.alerts = sum(1 for m in run.log if m.kind == "alert")
        result.commands = len(run.taken)
        result.arbitration = arbitration(run)
        result.security = scores
        result.security_min = {n: float(scores[:, i].min()) for i, n in enumerate(names)} if len(scores) else {}
    return result


def arbitration(run: MissionRun) -> dict[str, float]:
    """What the arbiter decided over a mission: proposals announced (put to the operator, not
    decided at once), of them run when their window ran out, run early (accepted or authorised),
    vetoed, and open at the end; proposals held by the mode; the seconds announced proposals
    waited in all (to their closing or the mission's end); vetoes that came after the window
    had closed."""
    closed: dict[int, Any] = {}
    announced: dict[int, Any] = {}
    held = 0
    for d in run.arbiter.log:
        if d.subject != "proposal":
            continue
        if d.outcome == "wait":
            announced[d.proposal.id] = d
        elif d.proposal.id in announced:
            closed[d.proposal.id] = d
        held += d.outcome == "held"
    by = {"window": 0, "early": 0, "vetoed": 0}
    for d in closed.values():
        by["vetoed" if d.outcome == "vetoed" else "window" if d.reason.startswith("no veto") else "early"] += 1
    waited = sum((closed[k].time if k in closed else run.time) - d.time for k, d in announced.items())
    late = sum(1 for d in run.arbiter.log if d.subject == "command" and d.outcome == "rejected"
               and d.command.kind == "veto" and ("window closed" in d.reason or "is closed" in d.reason))
    return {"announced": len(announced), "run_after_window": by["window"], "run_early": by["early"],
            "vetoed": by["vetoed"], "open": len(announced) - len(closed), "held": held,
            "waited_seconds": float(waited), "late_vetoes": late}


def _outcome_message(result: MissionResult) -> Message:
    text = (f"mission {'accomplished' if result.success else 'failed (' + result.end + ')'} at "
            f"{result.mission_time:.0f} s: {result.targets_destroyed}/{result.targets} targets, {result.missiles_fired} missiles, "
            f"{len(result.lost)} aircraft lost, {result.replans} replans")
    return Message(result.mission_time, "team", "outcome", text, {"success": result.success, "end": result.end},
                   payload=result)


def _conclude(run: MissionRun | None, first, last, time: float, terminal: bool, seed: int, schedule, tracks,
              alive, stopped: bool = False, scenario: Scenario | None = None) -> MissionResult:
    """The end of a mission, in order: the executor reads the last observation, the result is
    built, and the executor logs it as the mission's last message."""
    if run is not None:
        run.finish(last, time)
    result = _outcome(run, first, last, time, terminal, seed, schedule, tracks, alive, stopped=stopped,
                      scenario=scenario)
    if run is not None:
        run.conclude(_outcome_message(result))
    return result


def _home(run: MissionRun, observation) -> bool:
    """Nothing more can be planned and every living aircraft is home."""
    if not run.no_plan:
        return False
    aircraft = MissionView(observation, run.layout).aircraft
    living = aircraft.alive
    base = run.layout.base
    return bool(np.all(np.hypot(aircraft.x[living] - base[0], aircraft.y[living] - base[1]) <= ARRIVAL_RADIUS))


@contextlib.contextmanager
def _one_torch_thread() -> Iterator[None]:
    """Run the policies' tiny batches (a few rows) on one torch thread: more threads only spin
    (30 ms a call instead of 0.7 ms on a busy 2-core machine); the previous count is restored."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)


def _task_kwargs(events, random_events: bool, scenario: Scenario | None = None) -> dict:
    kwargs = {"events": list(events), "random_events": bool(random_events)}
    if scenario is not None:
        kwargs["scenario"] = scenario
    return kwargs


def fly(seed: int, config: MissionConfig | None = None, events: Sequence = (), random_events: bool = False,
        progress: bool = False, on_decision: Callable[[Any, float], None] | None = None,
        until: float | None = None, operator=None, scenario: Scenario | None = None,
        stop: StopRequest | None = None) -> MissionResult:
    """Fly one mission on the dm_control environment of ``mission/hut``.

    Args:
        seed: The scenario seed (with ``scenario``: the seed of its dice).
        config: How to fly it (router, follower, planning bounds).
        events: Scripted events (``hut_mj.suite.events``).
        random_events: Also draw the scenario's random events.
        progress: Show a progress bar over mission time.
        on_decision: Called after every decision with the environment and the mission time
            (e.g. to record the flight in meshcat).
        until: Stop at this mission time (s) if the mission has not ended by then (its end is
            then ``stopped``).
        operator: Who supervises (``hut_mj.mission.operators``; reset by the caller), or None.
        scenario: A scenario file's world and team (``hut_mj.suite.scenario``) instead of the
            seeded one.
        stop: A stop request (``hut_mj.stopping.stop_requests``): once asked, the mission ends
            after the decision under way, as ``stopped`` (the caller says it was interrupted).

    Returns:
        The outcome.
    """
    config = check_config(config or MissionConfig(), None if scenario is None else scenario.time_limit)
    if until is not None and not (math.isfinite(until) and until > 0):
        raise ValueError(f"until must be a finite time > 0 s, got {until!r}")
    with _one_torch_thread():
        return _fly(seed, config, events, random_events, progress, on_decision, until, operator, scenario, stop)


def _fly(seed, config, events, random_events, progress, on_decision, until, operator, scenario,
         stop) -> MissionResult:
    flight = Flight(seed, config, events, random_events, operator=operator, on_decision=on_decision,
                    scenario=scenario)
    bar = _bar(progress, flight.time_limit, f"mission {seed}")
    stopped = False
    while not (stop is not None and stop.asked) and flight.advance():
        if bar is not None:
            bar.update(1)
        if until is not None and flight.time >= until:
            stopped = True
            break
    stopped = stopped or (stop is not None and stop.asked)
    if bar is not None:
        bar.close()
    return flight.result(stopped=stopped)


class Flight:
    """One mission on the dm_control environment of ``mission/hut``, a decision at a time:
    what :func:`fly` runs to the end, and what the console (``hut_mj.console``) paces in real
    time.

    Args:
        seed, events, random_events, operator, on_decision, scenario: As for :func:`fly`.
        config: How to fly it (checked by the caller, :func:`check_config`).

    Attributes:
        env: The environment.
        run: The executor.
        steering: The copy's steering.
        time: Mission time of the current observation, s.
        observation: The current observation.
        orders: The orders of the last decision (one per aircraft).
        over: The mission has ended (its last step, or the team home with nothing to plan).
    """

    def __init__(self, seed: int, config: MissionConfig, events: Sequence = (), random_events: bool = False,
                 operator=None, on_decision: Callable[[Any, float], None] | None = None,
                 scenario: Scenario | None = None):
        task_kwargs = {"random": seed, **_task_kwargs(events, random_events, scenario)}
        self.seed = int(seed)
        self.scenario = scenario
        self.env = suite.load("mission", "hut", task_kwargs=task_kwargs)
        self.layout = self.env.task.core.layout
        self.timestep = self.env.reset()
        self.first = self.timestep.observation
        self.schedule = self.env.task.core.event_schedule(0)
        self.run = MissionRun(config, operator=operator, seed=seed, layout=self.layout)
        self.steering = Steering(config, scenario)
        self.run.scripted_losses = scripted_losses(self.schedule)
        self.run.evaluator = _evaluator(config, self.env.physics.attach(self.env.task.core), 0, self.steering,
                                        self.seed, scenario)
        self.run.allocator = _allocator(config)
        self.time = 0.0
        self.orders: list[Order] = []
        self.tracks = [MissionView(self.first).aircraft.xyz.copy()]
        self.alive = [MissionView(self.first).aircraft.alive]
        self.on_decision = on_decision
        self.terminal = False
        self.over = self.timestep.last()
        if on_decision is not None:
            on_decision(self.env, self.time)

    @property
    def observation(self):
        return self.timestep.observation

    @property
    def time_limit(self) -> float:
        """The mission's time limit, s."""
        return float(self.env.task.core.time_limit)

    @property
    def decision_interval(self) -> float:
        """Mission seconds between decisions."""
        return float(self.env.task.core.decision_interval)

    def advance(self) -> bool:
        """Make one decision and fly it.

        Returns:
            Whether the mission goes on (False once it has ended; nothing more is flown).
        """
        if self.over:
            return False
        self.orders = self.run.step(self.timestep.observation, self.time)
        self.timestep = self.env.step(self.steering.action(self.orders, self.run.seen))
        self.time += self.env.task.core.decision_interval
        self.tracks.append(MissionView(self.timestep.observation).aircraft.xyz.copy())
        self.alive.append(MissionView(self.timestep.observation).aircraft.alive)
        if self.on_decision is not None:
            self.on_decision(self.env, self.time)
        self.terminal = self.timestep.last() and self.timestep.discount == 0.0
        self.over = self.timestep.last() or _home(self.run, self.timestep.observation)
        return not self.over

    def result(self, stopped: bool = False) -> MissionResult:
        """The outcome (call once, when the mission has ended or is stopped).

        Args:
            stopped: The mission was stopped before its end (its end is then ``stopped``).
        """
        return _conclude(self.run, self.first, self.timestep.observation, self.time, self.terminal, self.seed,
                         self.schedule, self.tracks, self.alive, stopped=stopped and not self.over,
                         scenario=self.scenario)


def fly_batch(seeds: Sequence[int], config: MissionConfig | None = None, events: Sequence = (),
              random_events: bool = False, progress: bool = False, nthread: int = 0,
              operators: Sequence | None = None, modes: Sequence[str] | None = None,
              scenario: Scenario | None = None, on_result: Callable[[int, MissionResult], None] | None = None,
              stop: StopRequest | None = None) -> list[MissionResult]:
    """Fly one mission per seed as the copies of one ``BatchedEnv``.

    Args:
        seeds: Scenario seeds (one copy each; a seed may repeat).
        config, events, random_events, progress, scenario: As for :func:`fly` (a scenario is
            flown by every copy, each with its seed's dice).
        nthread: MuJoCo batch threads (0: all cores).
        operators: One operator (or None) per copy.
        modes: One starting mode per copy (default ``config.mode``).
        on_result: Called with (copy, outcome) as each copy's mission ends (to keep it).
        stop: A stop request (``hut_mj.stopping``): once asked, the batch stops after the
            decision under way and raises :class:`~hut_mj.stopping.Interrupted`; the copies that
            ended had their ``on_result``.

    Returns:
        The outcomes, in seed order; copy i's equals ``fly(seeds[i], ...)`` with its operator
        and mode.

    Raises:
        Interrupted: ``stop`` was asked before every mission ended.
    """
    config = check_config(config or MissionConfig(), None if scenario is None else scenario.time_limit)
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("fly_batch needs at least one seed")
    for name, values in (("operators", operators), ("modes", modes)):
        if values is not None and len(values) != len(seeds):
            raise ValueError(f"{name} needs one entry per seed ({len(seeds)}), got {len(values)}")
    configs = [config if modes is None else replace(config, mode=m) for m in (modes or [config.mode] * len(seeds))]
    for c in configs:
        check_config(c, None if scenario is None else scenario.time_limit)
    with _one_torch_thread():
        return _fly_batch(seeds, configs, events, random_events, progress, nthread,
                          operators or [None] * len(seeds), scenario, on_result, stop)


def _fly_batch(seeds, configs, events, random_events, progress, nthread, operators, scenario, on_result,
               stop) -> list[MissionResult]:
    layout = None if scenario is None else scenario.layout()
    runs = [MissionRun(configs[c], copy=c, operator=operators[c], seed=seeds[c], layout=layout)
            for c in range(len(seeds))]
    for c, run in enumerate(runs):
        run.allocator = _allocator(configs[c])
    steering = [Steering(config, scenario) for config in configs]

    def act(c, mine, time):
        orders = runs[c].step(mine, time)
        return steering[c].action(orders, runs[c].seen)

    def attach(env):  # evaluators fly their rollouts from the batch's own copies
        for c, run in enumerate(runs):
            run.evaluator = _evaluator(configs[c], env.world, c, steering[c], seeds[c], scenario)

    return _batch(seeds, events, random_events, progress, nthread, f"{len(seeds)} missions", act, runs, on_result,
                  stop, attach=attach, scenario=scenario)


def scripted_losses(schedule: Sequence) -> dict[str, float]:
    """Aircraft -> the time of its scheduled ``loss`` event (what the executor names as a loss's
    cause)."""
    return {e.aircraft: float(e.time) for e in schedule if isinstance(e, suite_events.Loss)}


def _batch(seeds, events, random_events, progress, nthread, label, act, runs=None, on_result=None,
           stop=None, attach=None, scenario=None) -> list[MissionResult]:
    """Step one ``BatchedEnv`` copy per seed, ``act(copy, observation, time) -> action``, until
    every copy's first mission has ended; the outcomes in seed order (``runs``: each copy's
    executor, or None for a policy without one; ``on_result(copy, outcome)`` as each ends; a
    ``stop`` asked raises Interrupted after the decision under way)."""
    n = len(seeds)
    env = BatchedEnv("mission", "hut", n, seeds=seeds, task_kwargs=_task_kwargs(events, random_events, scenario),
                     nthread=nthread)
    observation = env.reset().observation
    if attach is not None:
        attach(env)
    first = [{k: v[c].copy() for k, v in observation.items()} for c in range(n)]
    schedules = [env.core.event_schedule(c) for c in range(n)]
    for c in range(n if runs is not None else 0):
        runs[c].scripted_losses = scripted_losses(schedules[c])
    tracks = [[MissionView(first[c]).aircraft.xyz.copy()] for c in range(n)]
    alive = [[MissionView(first[c]).aircraft.alive] for c in range(n)]
    results: list[MissionResult | None] = [None] * n
    time = 0.0
    bar = _bar(progress, env.core.time_limit, label)
    while any(r is None for r in results):
        if stop is not None and stop.asked:
            if bar is not None:
                bar.close()
            done = sum(r is not None for r in results)
            raise Interrupted(stop.signal, f"{done} of the batch's {n} missions had ended")
        actions = np.tile(neutral_action(scenario), (n, 1))
        for c in range(n):
            if results[c] is None:
                actions[c] = act(c, {k: v[c] for k, v in observation.items()}, time)
        step = env.step(actions)
        time += env.core.decision_interval
        last = step.last()
        for c in range(n):
            if results[c] is not None:
                continue
            final = step.final_observation if last[c] else step.observation
            mine = {k: v[c] for k, v in final.items()}
            tracks[c].append(MissionView(mine).aircraft.xyz.copy())
            alive[c].append(MissionView(mine).aircraft.alive)
            run = None if runs is None else runs[c]
            if last[c] or (run is not None and _home(run, mine)):
                results[c] = _conclude(run, first[c], mine, time, bool(last[c] and step.discount[c] == 0.0),
                                      seeds[c], schedules[c], tracks[c], alive[c], scenario=scenario)
                if on_result is not None:
                    on_result(c, results[c])
        observation = step.observation
        if bar is not None:
            bar.update(1)
            bar.set_postfix(done=sum(r is not None for r in results))
    if bar is not None:
        bar.close()
    return results


def _bar(progress: bool, total: float, desc: str):
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=int(math.ceil(total)), desc=desc, unit="s", leave=False)


def fly_heuristic_batch(seeds: Sequence[int], events: Sequence = (), random_events: bool = False,
                        progress: bool = False, nthread: int = 0, scenario: Scenario | None = None,
                        on_result: Callable[[int, MissionResult], None] | None = None,
                        stop: StopRequest | None = None) -> list[MissionResult]:
    """The scripted baseline on the same missions: the suite's ``heuristic`` policy (aircraft j
    flies to task location j mod 4 at 500 m and fires at a living target within 2.5 km), no
    plan, no replanning.

    Args:
        seeds, events, random_events, progress, nthread, scenario, on_result, stop: As for :func:`fly_batch`.

    Returns:
        The outcomes, in seed order (``run`` is None).
    """
    from hut_mj import policies

    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("fly_heuristic_batch needs at least one seed")
    policy = policies.make("heuristic", "mission", mission_suite.Mission(scenario=scenario).action_spec())

    def act(c, mine, time):
        return policy(mine)

    return _batch(seeds, events, random_events, progress, nthread, f"{len(seeds)} heuristic missions", act,
                  on_result=on_result, stop=stop, scenario=scenario)
