"""The plan executor: one mission's plan flown on the mission suite, monitored and replanned.

A :class:`MissionRun` holds one copy's mission. Every 1 s decision it reads the suite's
observation, and:

1. **monitors** what happened since the last decision: aircraft lost, targets and SAM sites
   destroyed, a pop-up SAM (enemy attack), a data link lost or restored, damage;
2. **tracks the running actions** in the simulation: a flight ends when the aircraft is within
   ``ARRIVAL_RADIUS`` of its place, fails when it overruns (``OVERRUN``); work on station
   (search, identify, assess, the operator's approval) ends after its planned duration; a
   strike or suppression ends when its unit is destroyed and fails when the missiles the plan
   gave it are spent without that;
3. **replans** from the current state when anything above calls for it (a loss, a failure or
   overrun, a target destroyed or missed, a pop-up SAM, a link lost or back, damage): the
   planner's world is rebuilt from the observation and what has been done
   (``hut_mj.mission.world``), actions under way are abandoned, and the new plan runs from now;
4. **starts the actions** whose agents are free and whose causal links and orderings (the plan
   tree's) are satisfied in the simulation, not at their planned times; an aircraft whose data
   link is down receives no new action but its flight home;
5. **issues orders** per aircraft (:class:`Order`): route to a point, loiter on a station,
   follow the formation's scout, hold; and which unit to fire at.

Behaviours of the planned actions: ``fly_to`` and ``return_to_base`` route to the place (an
escort flying to where its scout flies follows the scout in formation); ``search`` loiters on
station, ``search_escorted`` loiters the scout with the escort in formation; ``identify``,
``identify_confirmed`` and ``assess`` loiter on station; the MAV confirms an identification
from where it is, whatever else it is doing (its operator's confirmation over the data link
does not hold the aircraft: only the performer is occupied, see :func:`acting`);
``strike`` orbits the point nearest its target whose orbit no SAM site threatens (closer shots
hit more often) and fires on the orbit's near side, ``suppress`` fires from its station: one
missile per decision at the unit until it falls or the plan's missiles are spent; ``plan_mission`` is the operator's
approval. An aircraft with nothing to do loiters at its last place.

Every step is logged as a :class:`Message` with its mission time: what each agent starts,
finishes and fails and why, every event, plan and replan. Deterministic: the same observations
give the same orders and log.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

import hut_mj
from hut_mj import situation
from hut_mj.mission.world import BASE, LOITER_RADIUS, TEAM, TRANSIT_SPEED, MissionSnapshot, Progress, build_world
from hut_mj.suite import mission as mission_suite
from planner.errors import PlannerError
from planner.hut import build_problem, hut_social_rules
from planner.plan import Plan, PlannedAction
from planner.search import Planner, PlanningResult, SearchConfig
from planner.social import SocialRules

NAMES = tuple(name for name, _, _ in TEAM)
AIRFRAMES = tuple(airframe for _, airframe in hut_mj.TEAM)
#: [design] A flight ends within this distance of its place's point, m (about the loiter radius).
ARRIVAL_RADIUS = 400.0
#: [design] A flight that takes longer than factor x planned + slack seconds has failed.
OVERRUN = (2.0, 60.0)
#: [design] A strike fires once within its orbit's closest pass to the target + this, m, or
#: after FIRING_WAIT s from wherever it is (within missile range).
FIRING_SLACK = 150.0
FIRING_WAIT = 90.0
#: Actions that put an aircraft on its place's station for their planned duration.
_ON_STATION = {"search", "search_escorted", "identify", "identify_confirmed", "assess"}
_FLIGHTS = {"fly_to", "return_to_base"}
_WEAPONS = {"strike", "suppress"}
# the observation's columns
_X, _Y, _ALIVE, _MISSILES = 0, 1, 6, 7
_UNIT_X, _UNIT_Y, _UNIT_ALIVE, _UNIT_HITS, _UNIT_ACTIVE = 0, 1, 3, 4, 6
_LINK, _MAX_SPEED, _DAMAGED = 0, 1, 2


@dataclass(frozen=True)
class MissionConfig:
    """How a mission is flown and replanned.

    Attributes:
        router: Path planner of the flights: ``"astar"``, ``"d3qn"`` or ``"straight"``
            (``hut_mj.mission.steer.ROUTERS``).
        follower: Flocking follower of the escorts: ``cacer``, ``ddpg``, ``mpc``, ``greedy``,
            ``imitation`` (``control.followers``).
        plan_nodes: Node bound of the first plan's search.
        replan_nodes: Node bound of every replan's search (deterministic, unlike a time
            bound); the best plan found within it is flown.
        social: Social-rule weights of the plans (default: the HUT rules).
    """

    router: str = "astar"
    follower: str = "cacer"
    plan_nodes: int = 100_000
    replan_nodes: int = 20_000
    social: SocialRules = field(default_factory=hut_social_rules)


@dataclass(frozen=True)
class Message:
    """One line of the mission log.

    Attributes:
        time: Mission time, s.
        agent: The aircraft concerned, or ``"team"`` / ``"planner"``.
        kind: ``plan``, ``replan``, ``start``, ``finish``, ``fail``, ``abandon``, ``fire``,
            ``event`` or ``outcome``.
        text: What happened, in words.
        data: Machine-readable details (JSON-ready).
    """

    time: float
    agent: str
    kind: str
    text: str
    data: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready data."""
        return {"time": self.time, "agent": self.agent, "kind": self.kind, "text": self.text, "data": self.data}


@dataclass(frozen=True)
class Order:
    """What one aircraft is told to do this decision.

    Attributes:
        mode: ``"route"`` (fly to ``point`` from ``start`` around the threats), ``"loiter"``
            (orbit ``point``), ``"follow"`` (keep the flocking ring around aircraft
            ``leader``) or ``"hold"`` (wings level: a lost aircraft).
        point: Goal or orbit centre (x, y), m.
        start: Start of the route's leg.
        key: Identifies the leg or the pair across decisions.
        leader: Index of the aircraft to follow.
        fire: Unit row to fire one missile at, -1 for none.
    """

    mode: str
    point: tuple[float, float] = (0.0, 0.0)
    start: tuple[float, float] = (0.0, 0.0)
    key: Any = None
    leader: int = -1
    fire: int = -1


@dataclass
class ActionRun:
    """A planned action as it runs in the simulation.

    Attributes:
        plan: Which plan it belongs to (0: the first, then one per replan).
        action: The planned action (its times are relative to the plan's ``offset``).
        offset: Mission time at which its plan was made.
        deps: Indices (in its plan) of the actions that must be done before it starts.
        status: ``pending``, ``running``, ``done``, ``failed`` or ``abandoned``.
        start, end: Mission times it started and ended.
        start_xy: Where its first agent was when it started.
        missiles: Missiles the plan gives it (a strike: what its target needs; a suppression 1).
        orbit: Centre of the orbit a strike or suppression fires from (chosen when it starts).
        fired: Missiles fired so far (strike, suppress).
        reason: Why it failed or was abandoned.
    """

    plan: int
    action: PlannedAction
    offset: float
    deps: frozenset[int]
    missiles: int = 0
    status: str = "pending"
    orbit: tuple[float, float] | None = None
    start: float | None = None
    end: float | None = None
    start_xy: tuple[float, float] | None = None
    fired: int = 0
    reason: str | None = None

    @property
    def planned_start(self) -> float:
        return self.offset + self.action.start

    @property
    def planned_end(self) -> float:
        return self.offset + self.action.end


@dataclass
class PlanRecord:
    """One plan the mission flew.

    Attributes:
        time: Mission time it was made.
        trigger: Why (``"start"`` or the events that called for a replan).
        result: The planner's result (``None`` when no plan could be found).
        problem: The planning problem.
        seconds: Wall-clock planning time (world building and search).
        error: The planner's message when it found no plan.
    """

    time: float
    trigger: str
    result: PlanningResult | None
    problem: Any
    seconds: float
    error: str | None = None

    @property
    def plan(self) -> Plan | None:
        return None if self.result is None else self.result.best


def acting(action: PlannedAction) -> tuple[str, ...]:
    """The agents an action occupies in the simulation: all of its agents, but the supporter
    of ``identify_confirmed`` (the MAV's operator confirms over the data link from wherever the
    MAV is, doing whatever it does; the planner's joint action still puts the confirmation in
    the MAV's stream)."""
    if action.name == "identify_confirmed":
        return (action.args[0],)
    return action.agents


def dependencies(plan: Plan) -> list[frozenset[int]]:
    """For every action of ``plan``, the actions that must end before it may start: the
    previous action of each of its acting agents' streams (:func:`acting`), its causal links'
    producers, and every action of a subtree ordered before one of its ancestors' (the
    methods' orderings)."""
    deps: list[set[int]] = [set() for _ in plan.actions]
    for agent, stream in plan.streams().items():
        stream = [a for a in stream if agent in acting(a)]
        for before, after in zip(stream, stream[1:]):
            deps[after.index].add(before.index)
    for link in plan.links:
        deps[link.consumer].add(link.producer)
    under: dict[int, list[int]] = {}

    def collect(node_id: int) -> list[int]:
        node = plan.tree[node_id]
        found = [node.action] if node.action is not None else []
        for child in node.children:
            found.extend(collect(child))
        under[node_id] = found
        return found

    if plan.root >= 0:
        collect(plan.root)
        for node in plan.tree.values():
            for before, after in node.ordering:
                for consumer in under.get(after, ()):
                    deps[consumer].update(under.get(before, ()))
    return [frozenset(d - {i}) for i, d in enumerate(deps)]


class MissionRun:
    """One mission flown under its plan (see the module docstring).

    Args:
        config: How the mission is flown.
        copy: The copy (for keys of the steering's memory).
    """

    def __init__(self, config: MissionConfig | None = None, copy: int = 0):
        self.config = config or MissionConfig()
        self.copy = copy
        self.log: list[Message] = []
        self.plans: list[PlanRecord] = []
        self.runs: list[ActionRun] = []  # every action of every plan, as it ran
        self.current: list[ActionRun] = []  # the current plan's
        self.place_xy: dict[str, tuple[float, float]] = {BASE: (0.0, 0.0)}
        self.last_place: dict[str, str] = {name: BASE for name in NAMES}
        self.searched: set[str] = set()
        self.identified: set[str] = set()
        self.assessed: set[str] = set()
        self.planned = False
        self.fired = 0
        self.previous: dict[str, np.ndarray] | None = None
        self.time = 0.0
        self.no_plan = False

    # ------------------------------------------------------------------ one decision

    def step(self, observation, time: float) -> list[Order]:
        """One decision: monitor, track actions, replan if needed, start actions, give orders.

        Args:
            observation: This copy's mission observation (``aircraft``, ``units``,
                ``status``, ...).
            time: Mission time, s (0 at the first observation).

        Returns:
            One :class:`Order` per aircraft, in team order.
        """
        obs = {k: np.asarray(v) for k, v in observation.items()}
        self.time = float(time)
        if self.previous is None:
            self._replan(obs, "start")
        else:
            triggers = self._monitor(obs)
            triggers += self._track(obs)
            if triggers:
                self._replan(obs, "; ".join(triggers))
        for _ in range(len(self.current) + 1):  # start what is ready, end what ends at once
            if not self._start_ready(obs):
                break
            self._track(obs, only_instant=True)
        self.previous = obs
        return self._orders(obs)

    def finish(self, observation, time: float) -> None:
        """Read the mission's last observation (after its last decision): log what happened
        and end the actions it completes; nothing is replanned or started any more."""
        obs = {k: np.asarray(v) for k, v in observation.items()}
        self.time = float(time)
        if self.previous is not None:
            self._monitor(obs)
            self._track(obs, only_instant=True)
        self.previous = obs

    # ------------------------------------------------------------------ monitoring

    def _say(self, agent: str, kind: str, text: str, **data) -> None:
        self.log.append(Message(self.time, agent, kind, text, data))

    def _monitor(self, obs) -> list[str]:
        """What changed since the last decision (logged); returns the replan triggers."""
        before, now = self.previous, obs
        triggers = []
        for i, name in enumerate(NAMES):
            if before["aircraft"][i, _ALIVE] > 0.5 and now["aircraft"][i, _ALIVE] < 0.5:
                self._say(name, "event", f"{name} lost", x=float(now["aircraft"][i, _X]), y=float(now["aircraft"][i, _Y]))
                triggers.append(f"{name} lost")
            if "status" in now:
                was, link = before["status"][i, _LINK] > 0.5, now["status"][i, _LINK] > 0.5
                if was and not link:
                    self._say(name, "event", f"{name}: data link lost")
                    triggers.append(f"{name} link lost")
                elif link and not was:
                    self._say(name, "event", f"{name}: data link restored")
                    triggers.append(f"{name} link restored")
                if now["status"][i, _DAMAGED] > before["status"][i, _DAMAGED]:
                    self._say(name, "event", f"{name} damaged: maximum speed {now['status'][i, _MAX_SPEED]:.1f} m/s, "
                              f"{int(now['aircraft'][i, _MISSILES])} missiles left",
                              max_speed=float(now["status"][i, _MAX_SPEED]),
                              missiles=int(now["aircraft"][i, _MISSILES]))
                    triggers.append(f"{name} damaged")
        units_before, units = before["units"], now["units"]
        for row in range(len(units)):
            if units[row, _UNIT_ACTIVE] > units_before[row, _UNIT_ACTIVE]:
                x, y = float(units[row, _UNIT_X]), float(units[row, _UNIT_Y])
                self._say("team", "event", f"enemy attack: a SAM site pops up at ({x:.0f}, {y:.0f}) m",
                          unit=row, x=x, y=y, radar_range=float(units[row, 5]))
                triggers.append("pop-up SAM")
            if units_before[row, _UNIT_ALIVE] > 0.5 and units[row, _UNIT_ALIVE] < 0.5:
                what = _unit_name(row)
                attacker = self._attacker(row)
                self._say("team", "event", f"{what} destroyed" + (f" by {attacker}" if attacker else ""), unit=row)
                if attacker is None:
                    triggers.append(f"{what} destroyed")
        return triggers

    def _attacker(self, row: int) -> str | None:
        for run in self.current:
            if run.status == "running" and run.action.name in _WEAPONS and _weapon_row(run.action) == row:
                return run.action.args[0]
        return None

    # ------------------------------------------------------------------ actions

    def _track(self, obs, only_instant: bool = False) -> list[str]:
        """Finish or fail the running actions; returns replan triggers (failures). With
        ``only_instant`` it only ends what is complete already (an action just started whose
        goal holds), never fails anything."""
        triggers = []
        aircraft = obs["aircraft"]
        for run in self.current:
            if run.status != "running":
                continue
            action = run.action
            if any(aircraft[NAMES.index(a), _ALIVE] < 0.5 for a in action.agents):
                self._end(run, "failed", "an aircraft of it was lost")
                continue
            elapsed = self.time - run.start
            name = action.name
            if name in _FLIGHTS:
                actor = NAMES.index(action.args[0])
                point = self.place_xy[_destination(action)]
                if math.dist(aircraft[actor, :2], point) <= ARRIVAL_RADIUS:
                    self.last_place[action.args[0]] = _destination(action)
                    self._end(run, "done")
                elif not only_instant and elapsed > OVERRUN[0] * action.duration + OVERRUN[1]:
                    self._end(run, "failed", f"overran: {elapsed:.0f} s against {action.duration:.0f} s planned")
                    triggers.append(f"{action.label} overran")
            elif name in _WEAPONS:
                row = _weapon_row(action)
                if obs["units"][row, _UNIT_ALIVE] < 0.5:
                    self._end(run, "done")
                elif run.fired >= run.missiles and not only_instant:
                    hits = int(obs["units"][row, _UNIT_HITS])
                    self._end(run, "failed", f"missed: {_unit_name(row)} still stands after {run.fired} missile(s)"
                              f" ({hits} hit(s))")
                    triggers.append(f"{action.label} missed")
                elif aircraft[NAMES.index(action.args[0]), _MISSILES] < 1 and not only_instant:
                    self._end(run, "failed", "no missile left")
                    triggers.append(f"{action.label} without missiles")
            elif elapsed >= action.duration - 1e-9:
                if name in ("search", "search_escorted"):
                    self.searched.add(action.args[-1])
                elif name in ("identify", "identify_confirmed"):
                    self.identified.add(action.args[-1])
                elif name == "assess":
                    self.assessed.add(action.args[-1])
                elif name == "plan_mission":
                    self.planned = True
                self._end(run, "done")
        return triggers

    def _end(self, run: ActionRun, status: str, reason: str | None = None) -> None:
        run.status, run.end, run.reason = status, self.time, reason
        agent = run.action.agents[0]
        if status == "done":
            self._say(agent, "finish", f"{agent} finished {run.action.label}", action=run.action.label, plan=run.plan)
        elif status == "failed":
            self._say(agent, "fail", f"{agent} failed {run.action.label}: {reason}", action=run.action.label,
                      plan=run.plan, reason=reason)
        else:
            self._say(agent, "abandon", f"{agent} abandoned {run.action.label} ({reason})", action=run.action.label,
                      plan=run.plan)

    def _busy(self) -> set[str]:
        return {a for run in self.current if run.status == "running" for a in acting(run.action)}

    def _start_ready(self, obs) -> bool:
        started = False
        busy = self._busy()
        aircraft, status = obs["aircraft"], obs.get("status")
        for run in self.current:
            if run.status != "pending":
                continue
            action = run.action
            if busy.intersection(acting(action)):
                continue
            if any(self.current[d].status != "done" for d in run.deps):
                continue
            rows = [NAMES.index(a) for a in action.agents]
            if any(aircraft[i, _ALIVE] < 0.5 for i in rows):
                continue
            if status is not None and action.name != "return_to_base" and any(status[i, _LINK] < 0.5 for i in rows):
                continue  # no orders reach it; its flight home is its own lost-link procedure
            run.status, run.start = "running", self.time
            run.start_xy = (float(aircraft[rows[0], _X]), float(aircraft[rows[0], _Y]))
            busy.update(acting(action))
            started = True
            self._say(action.agents[0], "start", f"{action.agents[0]} starts {action.label}", action=action.label,
                      plan=run.plan, planned_start=run.planned_start, planned_end=run.planned_end)
        return started

    # ------------------------------------------------------------------ planning

    def _replan(self, obs, trigger: str) -> None:
        for run in self.current:
            if run.status == "running":
                self._end(run, "abandoned", "replanned")
            elif run.status == "pending":
                run.status, run.reason = "abandoned", "replanned"
        aircraft = obs["aircraft"]
        at = {}
        for i, name in enumerate(NAMES):
            place = self.last_place[name]
            if place in self.place_xy and math.dist(aircraft[i, :2], self.place_xy[place]) < 2.0 * LOITER_RADIUS:
                at[name] = place
        progress = Progress(frozenset(self.searched), frozenset(self.identified), frozenset(self.assessed),
                            self.planned)
        started = _time.perf_counter()
        snapshot = MissionSnapshot.from_observation(obs, self.time, at=at, progress=progress)
        problem = build_problem(build_world(snapshot))
        nodes = self.config.plan_nodes if not self.plans else self.config.replan_nodes
        config = SearchConfig(social=self.config.social, max_nodes=nodes)
        error = None
        try:
            result = Planner(problem, config).plan()
        except PlannerError as caught:
            result, error = None, str(caught)
        seconds = _time.perf_counter() - started
        record = PlanRecord(self.time, trigger, result, problem, seconds, error)
        self.plans.append(record)
        number = len(self.plans) - 1
        kind = "plan" if number == 0 else "replan"
        view = problem.initial_state().view()
        for place in problem.schema().by_type["Location"]:
            self.place_xy[place] = (float(view.get(place, "x")), float(view.get(place, "y")))
        if result is None:
            self.no_plan = True
            self.current = []
            self._say("planner", kind, f"no plan after {trigger}: {error.splitlines()[0]}; the team flies home",
                      trigger=trigger, seconds=seconds, error=error)
            return
        plan = result.best
        deps = dependencies(plan)
        static = problem.schema().static
        self.current = [ActionRun(number, action, self.time, deps[action.index], _missiles_of(action, static))
                        for action in plan.actions]
        self.runs.extend(self.current)
        self.no_plan = False
        self._say("planner", kind,
                  f"{'planned' if number == 0 else 'replanned after ' + trigger}: {len(plan.actions)} actions, "
                  f"makespan {plan.makespan:.0f} s, cost {plan.cost.total:.2f}, "
                  f"{result.stats.nodes_expanded} nodes in {seconds * 1000:.0f} ms"
                  + ("" if result.optimal else " (best within the node bound)"),
                  trigger=trigger, seconds=seconds, nodes=result.stats.nodes_expanded, optimal=result.optimal,
                  makespan=plan.makespan, cost=plan.cost.total, plan=number)

    # ------------------------------------------------------------------ orders

    def _orders(self, obs) -> list[Order]:
        aircraft = obs["aircraft"]
        doing: dict[str, ActionRun] = {}
        for run in self.current:
            if run.status == "running":
                for agent in acting(run.action):
                    doing[agent] = run
        orders = []
        for i, name in enumerate(NAMES):
            if aircraft[i, _ALIVE] < 0.5:
                orders.append(Order("hold"))
                continue
            run = doing.get(name)
            orders.append(self._order(i, name, run, doing, obs))
        return orders

    def _loiter_at(self, place: str) -> Order:
        return Order("loiter", point=self.place_xy[place])

    def _order(self, i: int, name: str, run: ActionRun | None, doing, obs) -> Order:
        aircraft = obs["aircraft"]
        if self.no_plan:  # nothing to plan any more: everyone flies home
            return self._route(name, BASE, ("home", self.copy, name), aircraft)
        if run is None:
            return self._loiter_at(self.last_place[name])
        action = run.action
        if action.name in _FLIGHTS:
            dest = _destination(action)
            scout = _scout_of(name)
            if scout is not None:
                lead = doing.get(scout)
                if lead is not None and lead.action.name == "fly_to" and _destination(lead.action) == dest:
                    return Order("follow", leader=NAMES.index(scout), key=(self.copy, name))
            return self._route(name, dest, (self.copy, name, run.plan, action.index), aircraft, run.start_xy)
        if action.name == "search_escorted" and name == action.args[1]:
            return Order("follow", leader=NAMES.index(action.args[0]), key=(self.copy, name))
        if action.name in _ON_STATION:  # the performer is on its station (the MAV confirms from where it is)
            return self._loiter_at(self.last_place[name])
        if action.name in _WEAPONS:
            row = _weapon_row(action)
            target = (float(obs["units"][row, _UNIT_X]), float(obs["units"][row, _UNIT_Y]))
            if run.orbit is None:
                run.orbit = self._firing_orbit(action, target, obs)
            order = Order("loiter", point=run.orbit)
            distance = math.dist(aircraft[i, :2], target)
            nearest = abs(math.dist(run.orbit, target) - LOITER_RADIUS)  # the orbit's closest pass
            ready = distance <= nearest + FIRING_SLACK or self.time - run.start >= FIRING_WAIT
            if (run.fired < run.missiles and aircraft[i, _MISSILES] >= 1 and ready
                    and distance < mission_suite.MISSILE_RANGE):
                run.fired += 1
                self.fired += 1
                self._say(name, "fire", f"{name} fires at {_unit_name(row)} from {distance:.0f} m",
                          unit=row, distance=distance, action=action.label)
                order = replace(order, fire=row)
            return order
        return self._loiter_at(self.last_place[name])  # plan_mission: the operator approves

    def _firing_orbit(self, action: PlannedAction, target: tuple[float, float], obs) -> tuple[float, float]:
        """The orbit a strike fires from: of the orbits no SAM site threatens (Ts of the living
        SAMs 0 all round), the one centred nearest the target (closer shots hit more often:
        P(hit) = 0.9 (1 - d / 4 km)^0.5); the station's when there is none nearer. Candidate
        centres lie on rings around the target every 100 m out to the station's distance, 24
        bearings. A suppression fires from its station (its target is the SAM itself). [design:
        docs/mission.md has what a clearance margin around the orbit did.]"""
        station = self.place_xy[self.last_place[action.args[0]]]
        if action.name != "strike":
            return station
        sams = mission_suite.units_from_observation(obs["units"], sams_only=True)
        angles = np.linspace(0.0, 2 * math.pi, 24, endpoint=False)
        unit = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
        limit = math.dist(station, target)
        for radius in np.arange(0.0, limit, 100.0):
            centres = np.asarray(target) + radius * unit[: 1 if radius == 0.0 else 24]
            orbits = centres[:, None, :] + LOITER_RADIUS * unit[None]
            clear = len(sams) == 0 or ~(situation.combined_threat(orbits, sams) > 0.0).any(axis=1)
            if np.any(clear):
                x, y = centres[int(np.argmax(clear))]
                return (float(x), float(y))
        return station

    def _route(self, name: str, place: str, key, aircraft, start=None) -> Order:
        i = NAMES.index(name)
        origin = start if start is not None else (float(aircraft[i, _X]), float(aircraft[i, _Y]))
        return Order("route", point=self.place_xy[place], start=origin, key=key)

    # ------------------------------------------------------------------ results

    @property
    def replans(self) -> list[PlanRecord]:
        """The plans made after the first."""
        return self.plans[1:]


def _destination(action: PlannedAction) -> str:
    return BASE if action.name == "return_to_base" else action.args[1]


def _unit_name(row: int) -> str:
    if row < 2:
        return f"CT{row + 1}"
    if row < 2 + mission_suite.AREAS:
        return f"SAM{row - 1}"
    if row < 2 + 2 * mission_suite.AREAS:
        return f"radar{row - 1 - mission_suite.AREAS}"
    return f"pop-up SAM{row - 1 - 2 * mission_suite.AREAS}"


def _weapon_row(action: PlannedAction) -> int:
    """The unit row a strike (a target ``CT<k>``) or a suppression (the SAM of ``TL<k>``)
    fires at."""
    if action.name == "strike":
        return int(action.args[1][2:]) - 1
    return 1 + int(action.args[1][2:])


def _missiles_of(action: PlannedAction, static) -> int:
    """Missiles the plan gives an action: a suppression 1, a strike what its target needs."""
    if action.name == "suppress":
        return 1
    if action.name == "strike":
        return int(static[(action.args[1], "missiles_needed")])
    return 0


def _scout_of(name: str) -> str | None:
    """The scout (UAV_Z) of ``name``'s formation when ``name`` is its escort (UAV_ZD)."""
    for aircraft, kind, formation in TEAM:
        if aircraft == name and kind == "UAV_ZD" and formation is not None:
            return next(a for a, k, f in TEAM if f == formation and k == "UAV_Z")
    return None
