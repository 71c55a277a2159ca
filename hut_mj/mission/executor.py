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

**Modes and the operator** (``MissionConfig.mode``, docs/mission.md "The three modes"): task
starts, launches, path changes around a threat (mixed mode) and replans are put to a
``planner.arbiter.Arbiter`` as proposals, which run, wait for their veto window or the
operator's authorisation, or are held, as the mode decides. In mixed mode the UAVs also warn
of SAM threat beyond what the plan accepted (:meth:`MissionRun._alert`). Each decision the
operator (``hut_mj.mission.operators``) sees the new messages and the :class:`Display` and
answers with commands, which the arbiter checks (a rejection is logged, the mission goes on) and
the aircraft carry out (:class:`Override`) before they go back to the plan. Every aircraft's
security state is tracked (``hut_mj.mission.security``).

Every step is logged as a :class:`Message` with its mission time: what each agent starts,
finishes and fails and why, every event, plan and replan, proposal, alert, decision and
command. Deterministic: the same observations and operator commands give the same orders and
log.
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
from hut_mj.mission.display import AircraftView, Display, TargetView
from hut_mj.mission.security import SecurityTracker
from hut_mj.mission.steer import loiter_radius
from hut_mj.mission.world import (BASE, LOITER_RADIUS, PLACES, TARGETS, TEAM, TRANSIT_SPEED, MissionSnapshot, Progress,
                                  build_world)
from hut_mj.suite import mission as mission_suite
from planner.arbiter import DEFAULT_VETO_WINDOW, DIRECTING, Arbiter, Command, Decision
from planner.errors import PlannerError
from planner.hut import ActionTimes, build_problem, hut_social_rules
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
            ``imitation``, a ``*.pt`` checkpoint (``hut_mj.policies.resolve``).
        plan_nodes: Node bound of the first plan's search.
        replan_nodes: Node bound of every replan's search (deterministic, unlike a time
            bound); the best plan found within it is flown.
        social: Social-rule weights of the plans (default: the HUT rules).
        mode: How the human and the team share the decisions: ``autonomous``, ``following``
            or ``mixed`` (``planner.arbiter``); an operator may switch it during the mission.
        veto_window: Seconds a mixed-mode announcement waits for a veto.
    """

    router: str = "astar"
    follower: str = "cacer"
    plan_nodes: int = 100_000
    replan_nodes: int = 20_000
    social: SocialRules = field(default_factory=hut_social_rules)
    mode: str = "autonomous"
    veto_window: float = DEFAULT_VETO_WINDOW


@dataclass(frozen=True)
class Message:
    """One line of the mission log.

    Attributes:
        time: Mission time, s.
        agent: The aircraft concerned, or ``"team"`` / ``"planner"``.
        kind: ``plan``, ``replan``, ``start``, ``finish``, ``fail``, ``abandon``, ``fire``,
            ``event``, ``proposal`` (an announcement put to the operator: ``data`` is the
            proposal), ``alert`` (the UAVs warn of a threat), ``decision`` (the arbiter's, with
            its reason), ``command`` (the operator's, as taken) or ``outcome``.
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
        mode: ``"route"`` (fly to ``point`` from ``start`` around the threats), ``"direct"``
            (fly straight to ``point``: an operator's command, a vetoed path change),
            ``"loiter"`` (orbit ``point``), ``"follow"`` (keep the flocking ring around
            aircraft ``leader``) or ``"hold"`` (wings level: a lost aircraft).
        point: Goal or orbit centre (x, y), m.
        start: Start of the route's leg.
        key: Identifies the leg or the pair across decisions.
        leader: Index of the aircraft to follow.
        fire: Unit row to fire one missile at, -1 for none.
        threats: The threats a route avoids, when not the ones observed now (following mode's
            preplanned paths: those known at the mission's start).
    """

    mode: str
    point: tuple[float, float] = (0.0, 0.0)
    start: tuple[float, float] = (0.0, 0.0)
    key: Any = None
    leader: int = -1
    fire: int = -1
    threats: Any = None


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
        proposal: The open proposal announcing it (its start, or its launch), if any.
        approved: Its start was let through by the arbiter.
        cleared: Its launch was let through (a strike or suppression fires only then).
        again: Not before this time is it announced again (after a veto).
        straight: Its path change was vetoed: it flies straight.
    """

    plan: int
    action: PlannedAction
    offset: float
    deps: frozenset[int]
    missiles: int = 0
    status: str = "pending"
    orbit: tuple[float, float] | None = None
    proposal: int | None = None
    approved: bool = False
    cleared: bool = False
    again: float = 0.0
    straight: bool = False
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
        sams: The SAM sites known when it was made (``situation.Units``): the threat its
            stations accept.
    """

    time: float
    trigger: str
    result: PlanningResult | None
    problem: Any
    seconds: float
    error: str | None = None
    sams: Any = None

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


@dataclass
class Override:
    """An operator's command an aircraft is carrying out (its plan waits meanwhile).

    Attributes:
        command: The command.
        start: When it was taken, s.
        point: Where it flies or loiters (goto, hold, search, strike, return).
        start_xy: Where the aircraft was then.
        fired: Missiles fired (strike).
        missiles: Missiles it may fire (strike: the hits its target still needs).
    """

    command: Command
    start: float
    point: tuple[float, float]
    start_xy: tuple[float, float]
    fired: int = 0
    missiles: int = 0


#: [design] An operator's ``hold`` keeps the aircraft on an orbit where it is for this long, s.
HOLD_SECONDS = 30.0
#: The operator's commands whose end calls for a replan (outside following mode): they change
#: what the team knows or has (a place searched, a target struck, an aircraft gone home);
#: after a ``goto`` or ``hold`` the interrupted action simply resumes.
REPLAN_AFTER = ("search", "strike", "return")
#: Replan triggers after which the current plan can still run to its end (later, or with a
#: slower aircraft): the operator may weigh the new allocation against keeping it.
WORKABLE_AFTER = ("link restored", "damaged", "overran")
#: [design] An announcement the operator vetoed is made again after this long, s.
ANNOUNCE_AGAIN = 20.0
#: [design] The UAVs warn (mixed mode) when an aircraft's exposure over the next
#: ``ALERT_AHEAD`` s to SAM threat beyond what its plan accepted reaches ``ALERT_EXPOSURE``
#: Ts x s (a 2.5 % kill risk: Ts 0.05 above the plan's for 15 s), once per aircraft and SAM per
#: ``ALERT_AGAIN`` s.
ALERT_AHEAD, ALERT_EXPOSURE, ALERT_AGAIN = 15.0, 0.75, 30.0


class MissionRun:
    """One mission flown under its plan (see the module docstring).

    Args:
        config: How the mission is flown.
        copy: The copy (for keys of the steering's memory).
        operator: Who supervises (``hut_mj.mission.operators``): it sees the log and the
            display every decision and answers with commands; ``None`` for no operator.
    """

    def __init__(self, config: MissionConfig | None = None, copy: int = 0, operator=None):
        self.config = config or MissionConfig()
        self.copy = copy
        self.operator = operator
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
        self.arbiter = Arbiter(self.config.mode, self.config.veto_window, aircraft=NAMES,
                               places=PLACES, targets=TARGETS)
        self.overrides: dict[str, Override] = {}
        self.withdrawn: set[str] = set()  # sent home by the operator: no more tasks
        self.security = SecurityTracker(NAMES)
        self.commands: list[Command] = []  # the operator's, waiting for their time
        self.taken: list[Command] = []  # every command the arbiter took
        #: Every command the operator sent, at the decision that took it up (the session's record:
        #: as a script, ``hut_mj.mission.operators.write_script``, it replays the mission exactly).
        self.received: list[Command] = []
        self._owners: dict[int, Any] = {}  # proposal id -> what it announced
        self._announced: set[int] = set()  # proposals put to the operator (not decided at once)
        self._read = 0  # arbiter decisions already acted on
        self._told = 0  # log messages the operator has seen
        self._checked = False  # the operator's skipped script entries logged
        self._alerted: dict[tuple[str, int], float] = {}
        self._start_units = None  # the threats known at the start: following mode's preplanned paths

    # ------------------------------------------------------------------ one decision

    def step(self, observation, time: float) -> list[Order]:
        """One decision: monitor, track actions, let the arbiter decide what was announced and
        what the operator commanded, replan if needed, start actions, warn, give orders.

        Args:
            observation: This copy's mission observation (``aircraft``, ``units``,
                ``status``, ...).
            time: Mission time, s (0 at the first observation).

        Returns:
            One :class:`Order` per aircraft, in team order.
        """
        obs = {k: np.asarray(v) for k, v in observation.items()}
        self.time = float(time)
        due = getattr(self.operator, "due", None)
        if due is not None:  # an operator that answers between decisions (a person at the console)
            self.commands.extend(due(self.time))
            self.commands.sort(key=lambda c: c.time)
        if self.previous is None:
            self._start_units = mission_suite.units_from_observation(obs["units"])
            self._adopt(self._plan(obs, "start"))
        else:
            triggers = self._monitor(obs)
            triggers += self._track(obs)
            triggers += self._track_overrides(obs)
            self._arbitrate(self.arbiter.tick(self.time))
            triggers += self._command(obs)
            if triggers:
                self._replan(obs, "; ".join(triggers))
        for _ in range(len(self.current) + 1):  # start what is ready, end what ends at once
            if not self._start_ready(obs):
                break
            self._track(obs, only_instant=True)
        if self.arbiter.mode == "mixed":
            self._alert(obs)
        self.security.update(self.time, obs)
        self.previous = obs
        orders = self._orders(obs)
        self._consult(obs)
        return orders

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
        busy = {a for run in self.current if run.status == "running" for a in acting(run.action)}
        return busy | set(self.overrides)

    def _start_ready(self, obs) -> bool:
        """Start the actions that are ready (see the module docstring); under the mixed mode each
        is announced first and starts when its window passes (strikes and suppressions start
        at once: their launch is what is announced)."""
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
            if not run.approved and action.name not in _WEAPONS and action.name != "plan_mission":
                if run.proposal is not None or self.time < run.again:
                    continue  # announced, or vetoed and not yet announced again
                decision = self.arbiter.propose(self.time, action.agents[0], "task", action.label,
                                                self._task_data(action))
                self._owners[decision.proposal.id] = run
                run.proposal = decision.proposal.id if decision.outcome == "wait" else None
                self._arbitrate([decision])
                if not run.approved:
                    continue
            run.status, run.start = "running", self.time
            run.start_xy = (float(aircraft[rows[0], _X]), float(aircraft[rows[0], _Y]))
            busy.update(acting(action))
            started = True
            self._say(action.agents[0], "start", f"{action.agents[0]} starts {action.label}", action=action.label,
                      plan=run.plan, planned_start=run.planned_start, planned_end=run.planned_end)
            if action.name == "fly_to" and self.arbiter.mode == "mixed":
                self._announce_path(run, obs)
        return started

    def _task_data(self, action: PlannedAction) -> dict[str, Any]:
        place = _destination(action) if action.name in _FLIGHTS else self.last_place[action.args[0]]
        tables = self.plans[-1].problem.schema().static[("Mission", "tables")] if self.plans else None
        threat = tables.site_threat.get(place, 0.0) if tables is not None else 0.0
        kind = next(k for n, k, _ in TEAM if n == action.agents[0])
        return {"action": action.label, "place": place, "site_threat": float(threat), "kind": kind}

    def _announce_path(self, run: ActionRun, obs) -> None:
        """A flight whose straight leg crosses SAM cover turns away from it: announced (mixed
        mode); a veto makes it fly the straight leg."""
        sams = mission_suite.units_from_observation(obs["units"], sams_only=True)
        if not len(sams):
            return
        i = NAMES.index(run.action.args[0])
        state = obs["aircraft"][i]
        goal = np.asarray(self.place_xy[_destination(run.action)], float)
        points = straight_leg(state[:2], float(state[3]), goal, loiter_radius(max(float(state[4]), 1.0)))
        tp = situation.unit_threats(points, sams)
        if not (tp > 0.0).any():
            return
        exposure = float(situation.combine(tp).sum() * LEG_STEP / TRANSIT_SPEED)  # Ts x s
        around = _unit_name(int(mission_suite.unit_rows(obs["units"], sams_only=True)[int(np.argmax(tp.max(axis=0)))]))
        name = run.action.args[0]
        decision = self.arbiter.propose(self.time, name, "path",
                                        f"{name} routes around {around} on its way to {run.action.args[1]}",
                                        {"around": around, "straight_exposure": exposure, "route_exposure": 0.0,
                                         "goal": [float(goal[0]), float(goal[1])]})
        self._owners[decision.proposal.id] = run
        self._arbitrate([decision])

    # ------------------------------------------------------------------ planning

    def _replan(self, obs, trigger: str) -> None:
        """Replan after ``trigger``, as the mode allows: at once (autonomous), announced with a
        veto window (mixed: the current plan runs on meanwhile), or not at all (following: the
        UAVs keep the plan; only the operator's commands change what they do)."""
        if self.arbiter.mode == "following":
            decision = self.arbiter.propose(self.time, "team", "replan", f"replan after {trigger}", {"trigger": trigger})
            self._arbitrate([decision])
            return
        record = self._plan(obs, trigger)
        if self.arbiter.mode == "autonomous" or record.result is None:
            self._adopt(record)
            return
        changes = _changes(self.current, record.plan)
        workable = not self.no_plan and all(part.endswith(WORKABLE_AFTER) for part in trigger.split("; "))
        current_end = self._expected_end()
        decision = self.arbiter.propose(self.time, "team", "replan", f"new plan after {trigger}",
                                        {"trigger": trigger, "changes": changes, "cost": record.plan.cost.total,
                                         "makespan": record.plan.makespan, "new_end": self.time + record.plan.makespan,
                                         "current_end": current_end, "current_workable": workable})
        self._owners[decision.proposal.id] = record
        self._arbitrate([decision])

    def _expected_end(self) -> float | None:
        """When the current plan should end: its planned end, late by as much as its latest
        started action started late (``None`` without a plan)."""
        live = [run for run in self.current if run.status in ("pending", "running")]
        if not live:
            return None
        slip = max([0.0] + [run.start - run.planned_start for run in self.current if run.start is not None])
        return float(max(run.planned_end for run in live) + slip)

    def _plan(self, obs, trigger: str) -> PlanRecord:
        """A plan of the mission from the observed state (see the module docstring)."""
        aircraft = obs["aircraft"]
        at = {}
        for i, name in enumerate(NAMES):
            place = self.last_place[name]
            if (name not in self.overrides and place in self.place_xy
                    and math.dist(aircraft[i, :2], self.place_xy[place]) < 2.0 * LOITER_RADIUS):
                at[name] = place
        progress = Progress(frozenset(self.searched), frozenset(self.identified), frozenset(self.assessed),
                            self.planned)
        started = _time.perf_counter()
        snapshot = MissionSnapshot.from_observation(obs, self.time, at=at, progress=progress)
        if self.withdrawn:  # sent home by the operator: the plan may only bring them home
            comm = tuple(ok and name not in self.withdrawn for name, ok in zip(NAMES, snapshot.comm))
            snapshot = replace(snapshot, comm=comm)
        problem = build_problem(build_world(snapshot))
        nodes = self.config.plan_nodes if not self.plans else self.config.replan_nodes
        config = SearchConfig(social=self.config.social, max_nodes=nodes)
        error = None
        try:
            result = Planner(problem, config).plan()
        except PlannerError as caught:
            result, error = None, str(caught)
        return PlanRecord(self.time, trigger, result, problem, _time.perf_counter() - started, error,
                          mission_suite.units_from_observation(obs["units"], sams_only=True))

    def _adopt(self, record: PlanRecord) -> None:
        """Fly ``record``'s plan from now: what runs of the current plan is abandoned."""
        for run in self.current:
            if run.status == "running":
                self._end(run, "abandoned", "replanned")
            elif run.status == "pending":
                run.status, run.reason = "abandoned", "replanned"
        self.plans.append(record)
        number = len(self.plans) - 1
        kind = "plan" if number == 0 else "replan"
        trigger, result, problem, seconds = record.trigger, record.result, record.problem, record.seconds
        view = problem.initial_state().view()
        for place in problem.schema().by_type["Location"]:
            self.place_xy[place] = (float(view.get(place, "x")), float(view.get(place, "y")))
        if result is None:
            self.no_plan = True
            self.current = []
            self._say("planner", kind, f"no plan after {trigger}: {record.error.splitlines()[0]}; the team flies home",
                      trigger=trigger, seconds=seconds, error=record.error)
            return
        plan = result.best
        deps = dependencies(plan)
        static = problem.schema().static
        self.current = [ActionRun(number, action, self.time, deps[action.index], _missiles_of(action, static))
                        for action in plan.actions]
        self.runs.extend(self.current)
        self.no_plan = False
        made = "" if record.time == self.time else f" (made at t={record.time:g} s)"
        self._say("planner", kind,
                  f"{'planned' if number == 0 else 'replanned after ' + trigger}: {len(plan.actions)} actions, "
                  f"makespan {plan.makespan:.0f} s, cost {plan.cost.total:.2f}, "
                  f"{result.stats.nodes_expanded} nodes in {seconds * 1000:.0f} ms"
                  + ("" if result.optimal else " (best within the node bound)") + made,
                  trigger=trigger, seconds=seconds, nodes=result.stats.nodes_expanded, optimal=result.optimal,
                  makespan=plan.makespan, cost=plan.cost.total, plan=number)

    # ------------------------------------------------------------------ the arbiter and the operator

    def _arbitrate(self, decisions: Sequence[Decision]) -> None:
        """Act on the arbiter's new decisions (those given and any it logged meanwhile)."""
        for decision in self.arbiter.decisions(self._read):
            self._read += 1
            if decision.subject == "proposal" and decision.outcome == "wait":
                proposal = decision.proposal
                self._announced.add(proposal.id)
                self._say(proposal.agent, "proposal", f"{proposal.agent} proposes: {proposal.text}"
                          + ("" if math.isinf(proposal.deadline) else f" (runs at t={proposal.deadline:g} s unless vetoed)")
                          + (" - waits for authorisation" if math.isinf(proposal.deadline) else ""),
                          proposal=proposal.to_dict())
                continue
            if decision.subject != "proposal":
                continue  # the command's own message says how it was taken
            proposal = decision.proposal
            if decision.outcome != "run" or proposal.id in self._announced:
                self._say("arbiter", "decision", f"{proposal.text}: {decision.outcome} ({decision.reason})",
                          decision=decision.to_dict())
            owner = self._owners.pop(proposal.id, None)
            if owner is None:
                continue
            if isinstance(owner, PlanRecord):
                if decision.outcome == "run":
                    self._adopt(owner)
                continue
            run = owner
            if run.proposal == proposal.id:
                run.proposal = None
            if proposal.kind == "task":
                run.approved = decision.outcome == "run"
                if not run.approved:
                    run.again = decision.time + ANNOUNCE_AGAIN
            elif proposal.kind == "launch":
                run.cleared = decision.outcome == "run"
                if not run.cleared:
                    run.again = decision.time + ANNOUNCE_AGAIN
            elif proposal.kind == "path":
                run.straight = decision.outcome == "vetoed"

    def _command(self, obs) -> list[str]:
        """Take the operator's commands that are due; returns replan triggers."""
        due = [c for c in self.commands if c.time <= self.time + 1e-9]
        self.commands = [c for c in self.commands if c.time > self.time + 1e-9]
        triggers = []
        for command in due:
            self.received.append(replace(command, time=self.time))
            decision = self.arbiter.command(command)
            self._say(command.source, "command", f"{command.kind} from the {command.source}: "
                      f"{decision.outcome} ({decision.reason})", command=command.to_dict(), outcome=decision.outcome)
            if decision.outcome == "accepted":
                self.taken.append(command)
                if command.kind == "resume":
                    del self.overrides[command.aircraft]
                    self._say(command.aircraft, "finish", f"{command.aircraft} drops the operator's "
                              "command and resumes its plan", command=command.to_dict())
                elif command.kind in DIRECTING:
                    self._direct(command, obs)
                self.arbiter.directed = set(self.overrides)
            self._arbitrate([])
        return triggers

    def _direct(self, command: Command, obs) -> None:
        """An aircraft carries out an operator's command: what it was doing waits."""
        name = command.aircraft
        i = NAMES.index(name)
        here = (float(obs["aircraft"][i, _X]), float(obs["aircraft"][i, _Y]))
        for run in self.current:
            if run.status == "running" and name in acting(run.action):
                run.status, run.start, run.fired, run.orbit = "pending", None, 0, None
                run.approved = run.cleared = run.straight = False
                self._say(name, "abandon", f"{name} interrupts {run.action.label} for the operator's {command.kind}",
                          action=run.action.label, plan=run.plan)
        point, missiles = here, 0
        if command.kind == "goto":
            point = (float(command.x), float(command.y))
        elif command.kind == "return":
            point = self.place_xy[BASE]
            self.withdrawn.add(name)
        elif command.kind == "search":
            point = self.place_xy.get(command.place, here)
        elif command.kind == "strike":
            row = int(command.target[2:]) - 1
            target = (float(obs["units"][row, _UNIT_X]), float(obs["units"][row, _UNIT_Y]))
            point = self._firing_orbit(PlannedAction(-1, "strike", (name, command.target), (name,), 0, 0, 0),
                                       target, obs)
            missiles = max(1, mission_suite.HITS_TO_DESTROY[mission_suite.TARGET] - int(obs["units"][row, _UNIT_HITS]))
        self.overrides[name] = Override(command, self.time, point, here, missiles=missiles)
        self._say(name, "start", f"{name} starts the operator's {command.kind}", command=command.to_dict())

    def _track_overrides(self, obs) -> list[str]:
        """End the operator's commands that are done; returns replan triggers."""
        triggers = []
        aircraft = obs["aircraft"]
        for name, override in list(self.overrides.items()):
            i = NAMES.index(name)
            command, elapsed = override.command, self.time - override.start
            done = aircraft[i, _ALIVE] < 0.5
            distance = math.dist(aircraft[i, :2], override.point)
            if command.kind in ("goto", "return"):
                done |= distance <= ARRIVAL_RADIUS
            elif command.kind == "hold":
                done |= elapsed >= HOLD_SECONDS
            elif command.kind == "search":
                if distance <= 2.0 * LOITER_RADIUS and override.missiles == 0:
                    override.missiles, override.fired = -1, int(self.time)  # on station since
                if override.missiles == -1 and self.time - override.fired >= ActionTimes().search:
                    self.searched.add(command.place)
                    done = True
            elif command.kind == "strike":
                row = int(command.target[2:]) - 1
                done |= obs["units"][row, _UNIT_ALIVE] < 0.5 or override.fired >= override.missiles
                done |= aircraft[i, _MISSILES] < 1
            if not done:
                continue
            del self.overrides[name]
            if command.kind == "return":
                self.last_place[name] = BASE
            self._say(name, "finish", f"{name} finished the operator's {command.kind}", command=command.to_dict())
            if self.arbiter.mode != "following" and command.kind in REPLAN_AFTER:
                triggers.append(f"the operator's {command.kind} of {name} done")
        self.arbiter.directed = set(self.overrides)
        return triggers

    def _alert(self, obs) -> None:
        """The UAVs warn of SAM threat beyond what an aircraft's plan accepted (mixed mode), once
        per aircraft and SAM per ``ALERT_AGAIN`` s: when the exposure to the excess threat over
        the next ``ALERT_AHEAD`` s - along its course when it flies straight (:meth:`_straight_goal`),
        where it is otherwise - reaches ``ALERT_EXPOSURE`` (see :meth:`accepted_threat`)."""
        sams = mission_suite.units_from_observation(obs["units"], sams_only=True)
        if not len(sams):
            return
        aircraft = obs["aircraft"]
        rows = mission_suite.unit_rows(obs["units"], sams_only=True)
        ahead = np.linspace(0.0, ALERT_AHEAD, 4)
        for i, name in enumerate(NAMES):
            if aircraft[i, _ALIVE] < 0.5:
                continue
            accepted, _ = self.accepted_threat(name, obs)
            here, goal = aircraft[i, :2], self._straight_goal(name)
            reach = 0.0 if goal is None else min(float(np.linalg.norm(goal - here)), ALERT_AHEAD * aircraft[i, 4])
            course = np.zeros(2) if goal is None or reach <= 0.0 else (goal - here) / np.linalg.norm(goal - here)
            points = here + np.outer(ahead / ALERT_AHEAD * reach, course)
            tp = situation.unit_threats(points, sams)  # (points, units)
            excess = np.maximum(situation.combine(tp) - accepted, 0.0)
            exposure = float(np.trapezoid(excess, ahead))
            if exposure < ALERT_EXPOSURE:
                continue
            k = int(np.argmax(tp.max(axis=0)))
            key = (name, int(rows[k]))
            if self.time - self._alerted.get(key, -math.inf) < ALERT_AGAIN:
                continue
            self._alerted[key] = self.time
            ts = float(situation.combine(tp[0]))
            where = "in" if ts > accepted + ALERT_EXPOSURE / ALERT_AHEAD else "heading into"
            self._say(name, "alert", f"threat: {name} {where} the cover of {_unit_name(int(rows[k]))} (Ts {ts:.2f} "
                      f"here; {exposure:.2f} Ts s beyond its plan's within {ALERT_AHEAD:g} s)", aircraft=name,
                      threat=_unit_name(int(rows[k])), ts=ts, exposure=exposure, accepted=accepted,
                      x=float(sams.xy[k, 0]), y=float(sams.xy[k, 1]))

    def _straight_goal(self, name: str) -> np.ndarray | None:
        """Where the aircraft flies straight to, the course the UAVs assess ahead: an operator's
        ``goto``, or a flight whose path change around a threat was vetoed; ``None`` otherwise
        (routed flights avoid the known threats already, and an orbit goes nowhere)."""
        if name in self.overrides:
            override = self.overrides[name]
            return np.asarray(override.point, float) if override.command.kind == "goto" else None
        for run in self.current:
            if run.status == "running" and run.straight and name in acting(run.action):
                return np.asarray(self.place_xy[_destination(run.action)], float)
        return None

    def accepted_threat(self, name: str, obs) -> tuple[float, bool]:
        """The SAM threat Ts the plan accepted for ``name`` now, and whether it is on its
        station: working a place or waiting at one (within two orbit radii of it), where the
        plan accepted the highest Ts of its orbit's ring (one to two radii) under the SAMs known
        when it was made; elsewhere (flying, carrying out an operator's command) none."""
        if name in self.overrides or not self.plans or self.plans[-1].sams is None:
            return 0.0, False
        i = NAMES.index(name)
        running = [run for run in self.current if run.status == "running" and name in acting(run.action)]
        if running and running[0].action.name in _FLIGHTS:
            return 0.0, False
        centre = running[0].orbit if running and running[0].orbit is not None else None
        if centre is None:
            place = self.last_place[name]
            if place not in self.place_xy:
                return 0.0, False
            centre = self.place_xy[place]
        if math.dist(obs["aircraft"][i, :2], centre) > 2.0 * LOITER_RADIUS:
            return 0.0, False
        sams = self.plans[-1].sams
        if not len(sams):
            return 0.0, True
        angles = np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False)
        ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        points = np.asarray(centre, float) + LOITER_RADIUS * np.concatenate([ring, 2.0 * ring])
        return float(situation.combine(situation.unit_threats(points, sams)).max()), True

    def _consult(self, obs) -> None:
        """Show the operator the new messages and the display; keep its commands for their time."""
        if self.operator is None:
            self._told = len(self.log)
            return
        if not self._checked:  # what a lenient script skipped: rejected, in the log
            self._checked = True
            for problem in getattr(self.operator, "problems", ()):
                self._say(self.operator.name, "command", f"script entry rejected: {problem}", outcome="rejected",
                          problem=problem)
        messages = self.log[self._told:]
        self._told = len(self.log)
        for command in self.operator.observe(self.time, messages, self.display(obs)):
            self.commands.append(command)
        self.commands.sort(key=lambda c: c.time)

    def display(self, obs) -> Display:
        """What the operator sees now (``hut_mj.mission.display``)."""
        aircraft, status, counters = obs["aircraft"], obs.get("status"), obs.get("counters")
        doing: dict[str, str] = {}
        for run in self.current:
            if run.status == "running":
                for agent in run.action.agents:
                    doing[agent] = run.action.label
        for name, override in self.overrides.items():
            c = override.command
            doing[name] = " ".join(str(v) for v in (f"operator's {c.kind}", c.place or c.target) if v)
        views = []
        for i, (name, kind, _) in enumerate(TEAM):
            views.append(AircraftView(
                name, kind, float(aircraft[i, _X]), float(aircraft[i, _Y]), float(aircraft[i, 2]), float(aircraft[i, 3]),
                float(aircraft[i, 4]), bool(aircraft[i, _ALIVE] > 0.5), int(aircraft[i, _MISSILES]),
                bool(status is None or status[i, _LINK] > 0.5),
                float(status[i, _MAX_SPEED]) if status is not None else math.inf, self.security.now.get(name, 100.0),
                int(counters[i, 0]) if counters is not None else 0, int(counters[i, 1]) if counters is not None else 0,
                doing.get(name), self.last_place[name]))
        units = obs["units"]
        targets = tuple(TargetView(f"CT{k + 1}", float(units[k, _UNIT_X]), float(units[k, _UNIT_Y]),
                                   bool(units[k, _UNIT_ALIVE] > 0.5), int(units[k, _UNIT_HITS])) for k in range(2))
        plan: dict[str, list[str]] = {name: [] for name in NAMES}
        for run in self.current:
            if run.status == "pending":
                for agent in acting(run.action):
                    plan[agent].append(run.action.label)
        stations = {p: xy for p, xy in self.place_xy.items() if p.startswith("TL")}
        return Display(self.time, self.arbiter.mode, tuple(views), targets,
                       mission_suite.units_from_observation(units), np.asarray(obs["task_locations"]), stations,
                       self.arbiter.pending(), {k: tuple(v) for k, v in plan.items()},
                       sum(not t.alive for t in targets))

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
            if name in self.overrides:
                orders.append(self._commanded(i, name, self.overrides[name], obs))
                continue
            run = doing.get(name)
            orders.append(self._order(i, name, run, doing, obs))
        return orders

    def _commanded(self, i: int, name: str, override: Override, obs) -> Order:
        """The order of an aircraft carrying out an operator's command."""
        command = override.command
        key = ("command", self.copy, name, override.start)
        if command.kind == "goto":
            return Order("direct", point=override.point, start=override.start_xy, key=key)
        if command.kind == "hold":
            return Order("loiter", point=override.start_xy)
        if command.kind == "return":
            return self._route(name, BASE, key, obs["aircraft"], override.start_xy)
        if math.dist(obs["aircraft"][i, :2], override.point) > 2.0 * LOITER_RADIUS:
            return Order("route", point=override.point, start=override.start_xy, key=key, threats=self._threats())
        if command.kind == "strike":
            row = int(command.target[2:]) - 1
            target = (float(obs["units"][row, _UNIT_X]), float(obs["units"][row, _UNIT_Y]))
            distance = math.dist(obs["aircraft"][i, :2], target)
            nearest = abs(math.dist(override.point, target) - LOITER_RADIUS)
            if (override.fired < override.missiles and obs["aircraft"][i, _MISSILES] >= 1
                    and distance <= nearest + FIRING_SLACK and distance < mission_suite.MISSILE_RANGE):
                override.fired += 1
                self.fired += 1
                self._say(name, "fire", f"{name} fires at {_unit_name(row)} from {distance:.0f} m (operator's "
                          "command)", unit=row, distance=distance, action="strike (command)")
                return Order("loiter", point=override.point, fire=row)
        return Order("loiter", point=override.point)

    def _threats(self):
        """The threats routes avoid: following mode's preplanned paths know those of the
        mission's start only (the UAVs do not assess threats); otherwise those observed now."""
        return self._start_units if self.arbiter.mode == "following" else None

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
            if run.straight:  # its path change around a threat was vetoed
                return Order("direct", point=self.place_xy[dest], start=run.start_xy,
                             key=(self.copy, name, run.plan, action.index))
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
            ready &= run.fired < run.missiles and aircraft[i, _MISSILES] >= 1 and distance < mission_suite.MISSILE_RANGE
            if ready and not run.cleared and run.proposal is None and self.time >= run.again:
                p_hit = mission_suite.HIT_PROBABILITY * math.sqrt(max(0.0, 1.0 - distance / mission_suite.MISSILE_RANGE))
                decision = self.arbiter.propose(self.time, name, "launch",
                                                f"{name} fires {run.missiles - run.fired} missile(s) at {_unit_name(row)}",
                                                {"target": _unit_name(row), "distance": distance, "p_hit": p_hit,
                                                 "missiles": run.missiles - run.fired})
                self._owners[decision.proposal.id] = run
                run.proposal = decision.proposal.id if decision.outcome == "wait" else None
                self._arbitrate([decision])
            if ready and run.cleared:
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
        return Order("route", point=self.place_xy[place], start=origin, key=key, threats=self._threats())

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


#: Spacing of the points of :func:`straight_leg`, m.
LEG_STEP = 50.0


def straight_leg(position, course: float, goal, radius: float) -> np.ndarray:
    """Points every ``LEG_STEP`` m along the straight flight to ``goal`` as an aircraft flies
    it: a turn of ``radius`` from ``course`` towards the goal until it points at it, then the
    straight line (a path change vetoed, the leg whose exposure the operator weighs).

    Args:
        position: (2,) m.
        course: rad, counter-clockwise from east.
        goal: (2,) m.
        radius: Turn radius, m (> 0).

    Returns:
        (N, 2) points from ``position`` to ``goal``.
    """
    here, goal = np.asarray(position, float).copy(), np.asarray(goal, float)
    heading, step = float(course), LEG_STEP / radius  # rad turned per step
    points = [here.copy()]
    for _ in range(int(math.pi / step) + 1):  # at most half a circle
        off = math.remainder(math.atan2(goal[1] - here[1], goal[0] - here[0]) - heading, 2 * math.pi)
        if abs(off) <= step or np.linalg.norm(goal - here) <= LEG_STEP:
            break
        heading += math.copysign(step, off)
        here = here + LEG_STEP * np.array([math.cos(heading), math.sin(heading)])
        points.append(here.copy())
    length = float(np.linalg.norm(goal - here))
    n = max(1, int(length / LEG_STEP))
    line = here + np.linspace(0.0, 1.0, n + 1)[1:, None] * (goal - here)
    return np.concatenate([np.array(points), line])


def _changes(runs: Sequence[ActionRun], plan: Plan) -> list[list[str | None]]:
    """Per aircraft whose next action a new plan changes: [aircraft, old next, new next]."""
    old: dict[str, str] = {}
    for run in runs:
        if run.status in ("pending", "running"):
            for agent in acting(run.action):
                old.setdefault(agent, run.action.label)
    new: dict[str, str] = {}
    for action in sorted(plan.actions, key=lambda a: (a.start, a.index)):
        for agent in acting(action):
            new.setdefault(agent, action.label)
    return [[a, old.get(a), new.get(a)] for a in NAMES if old.get(a) != new.get(a)]
