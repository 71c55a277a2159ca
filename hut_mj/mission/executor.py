"""The plan executor: one mission's plan flown on the mission suite, monitored and replanned.

A :class:`MissionRun` holds one copy's mission and, like a dm_control ``Task``, owns the order
of what happens in one 1 s decision; each step is a part with one job and its own tests
(docs/architecture.md, "Inside the mission runtime"):

1. the **monitor** (``hut_mj.mission.monitor``) reads what changed since the last decision as
   typed events: aircraft lost, targets and SAM sites destroyed, a pop-up SAM (enemy attack),
   a data link lost or restored, damage;
2. the **action runs** (``hut_mj.mission.actions``) end or fail: a flight on arrival or
   overrun, work on station after its planned duration, a strike or suppression when its unit
   falls or its missiles are spent; the operator's commands end too
   (``hut_mj.mission.directives``);
3. the **proposal bridge** (``hut_mj.mission.bridge``) hands back what the arbiter decided
   (windows that ran out, a mode switch), and the operator's commands that are due are taken;
4. the **replanner** (``hut_mj.mission.planning``) plans again from the team's picture when
   anything above calls for it (a loss, a failure or overrun, a target destroyed or missed, a
   pop-up SAM, a link lost or back, damage, an operator's search, strike or return done), as
   the mode allows: at once (autonomous), announced with a veto window (mixed), not at all
   (following);
5. the actions whose agents are free and whose causal links and orderings are satisfied in the
   simulation **start** (announced first in mixed mode); an aircraft whose link is down
   receives no new action but its flight home;
6. in mixed mode the UAVs **warn** of SAM threat beyond what the plan accepted
   (``hut_mj.mission.alerts``); every aircraft's **security** state is updated;
7. the **order policy** (``hut_mj.mission.orders``, pure) gives every aircraft its order; its
   launches are put to the arbiter and its shots recorded here, in one place;
8. the **operator** sees the new messages and the **display** (``hut_mj.mission.display``)
   and answers with commands, kept for their time.

**Modes and the operator** (``MissionConfig.mode``, docs/mission.md "The three modes"): task
starts, launches, path changes around a threat (mixed mode) and replans are put to a
``planner.arbiter.Arbiter`` as proposals, which run, wait for their veto window or the
operator's authorisation, or are held, as the mode decides. The operator's commands are checked
by the arbiter (a rejection is logged, the mission goes on) and carried out by the aircraft
before they go back to the plan.

Every step is logged as a typed :class:`~hut_mj.mission.messages.Message` with its mission
time. Deterministic: the same observations and operator commands give the same orders and log.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

import hut_mj
from hut_mj import situation
from hut_mj.mission import answers, monitor
from hut_mj.mission.actions import (
    ARRIVAL_RADIUS,
    FLIGHTS,
    OVERRUN,
    WEAPONS,
    ActionRun,
    acting,
    changes,
    dependencies,
    destination,
    missiles_of,
    track,
    weapon_row,
)
from hut_mj.mission.alerts import ThreatWatch, accepted_threat, straight_goal
from hut_mj.mission.bridge import ProposalBridge
from hut_mj.mission.directives import HOLD_SECONDS, REPLAN_AFTER, Override, done
from hut_mj.mission.display import Display, build_display
from hut_mj.mission.messages import Message, event_agent
from hut_mj.mission.orders import (
    LEG_STEP,
    Intent,
    Order,
    OrderContext,
    firing_orbit,
    order_for,
    straight_leg,
)
from hut_mj.mission.picture import REPORTABLE, Picture, PictureConfig
from hut_mj.mission.planning import Knowledge, PlanRecord, Replanner
from hut_mj.mission.security import SecurityTracker
from hut_mj.mission.whatif import ProjectionConfig
from hut_mj.mission.steer import loiter_radius
from hut_mj.mission.world import BASE, TEAM, TRANSIT_SPEED, at_place_of, loiter_radius_of, team_of
from hut_mj.suite import mission as mission_suite
from hut_mj.suite.mission_view import DEFAULT_LAYOUT, Layout, MissionView
from planner.arbiter import ADVISED, DEFAULT_VETO_WINDOW, DIRECTING, REALLOCATING, Arbiter, Command
from planner.hut import hut_social_rules
from planner.plan import PlannedAction
from planner.social import SocialRules

__all__ = ["MissionConfig", "MissionRun", "Message", "Order", "PlanRecord", "ActionRun", "Override", "NAMES",
           "AIRFRAMES", "ARRIVAL_RADIUS", "OVERRUN", "HOLD_SECONDS", "REPLAN_AFTER", "WORKABLE_AFTER",
           "ANNOUNCE_AGAIN", "BASE", "acting", "dependencies", "straight_leg", "LEG_STEP"]

#: The default team's names and airframes (a scenario's: ``MissionRun.names``, ``layout.airframes``).
NAMES = tuple(name for name, _, _ in TEAM)

AIRFRAMES = tuple(airframe for _, airframe in hut_mj.TEAM)
#: Replan triggers after which the current plan can still run to its end (later, or with a
#: slower aircraft): the operator may weigh the new allocation against keeping it.
WORKABLE_AFTER = ("link restored", "damaged", "overran")
#: [design] An announcement the operator vetoed is made again after this long, s.
ANNOUNCE_AGAIN = 20.0
#: What ``MissionConfig.evaluate`` may name.
EVALUATED = ("command", "replan", "launch", "path", "task")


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
        evaluate: What the team evaluates on the physics in mixed mode (``EVALUATED``):
            ``command`` (every operator command that directs an aircraft: accepted, warned
            against, or countered, ``planner.arbiter.advise``) and the kinds of its own
            proposals (``replan``, ``launch``, ``path``, ``task``: their projected figures
            against their alternative go with the announcement). Nothing by default.
        projection: How the evaluations project (``hut_mj.mission.whatif.ProjectionConfig``).
        picture: What the team's picture of the enemy gets wrong, and what the pilot's own
            channel adds (``hut_mj.mission.picture.PictureConfig``; ``enabled=False``: the team
            sees the suite's ground truth).
        allocator: Who makes the weapon allocation, the choice between ``Strike`` and
            ``SuppressAndStrike`` for each defended target: ``planner`` (by cost), ``learned``
            (the shipped policy, ``hut_mj.mission.allocation``) or a ``*.pt`` checkpoint of one.
    """

    router: str = "astar"
    follower: str = "cacer"
    plan_nodes: int = 100_000
    replan_nodes: int = 20_000
    social: SocialRules = field(default_factory=hut_social_rules)
    mode: str = "autonomous"
    veto_window: float = DEFAULT_VETO_WINDOW
    evaluate: tuple[str, ...] = ()
    projection: ProjectionConfig = field(default_factory=ProjectionConfig)
    picture: PictureConfig = field(default_factory=PictureConfig)
    allocator: str = "planner"


def _scouts(layout: Layout = DEFAULT_LAYOUT) -> dict[str, str | None]:
    """Each escort's scout: the UAV_Z of a UAV_ZD's formation."""
    return layout.scouts()


class MissionRun:
    """One mission flown under its plan (see the module docstring).

    Args:
        config: How the mission is flown.
        copy: The copy (for keys of the steering's memory).
        operator: Who supervises (``hut_mj.mission.operators``): it sees the log and the
            display every decision and answers with commands; ``None`` for no operator.
        layout: The mission's observation rows and team (``hut_mj.suite.mission_view.Layout``;
            default the seeded scenarios'; a scenario file's ``Scenario.layout()``).
        seed: The mission's seed (the team's intelligence and its sensors' draws).

    Attributes:
        log: Every message, in order.
        plans: Every plan made (the first, then one per replan, adopted or not).
        runs: Every action of every adopted plan, as it ran; ``current`` the current plan's.
        knowledge: What the team knows has been done (places, progress).
        overrides: The operator's command each aircraft carries out now.
        withdrawn: Aircraft the operator sent home: no more tasks.
        taken: Every command the arbiter accepted.
        received: Every command the operator sent, at the decision that took it up (the
            session's record: as a script, ``hut_mj.mission.operators.write_script``, it replays
            the mission exactly).
        fired: Missiles the team fired.
        no_plan: Nothing more can be planned: everyone flies home.
    """

    def __init__(self, config: MissionConfig | None = None, copy: int = 0, operator=None, seed: int = 0,
                 layout: Layout | None = None):
        self.config = config or MissionConfig()
        self.copy = copy
        self.operator = operator
        self.seed = int(seed)
        #: The team's picture of the enemy (``hut_mj.mission.picture``; made at the first
        #: decision), or ``None`` when the team sees the ground truth.
        self.picture: Picture | None = None
        #: This decision's observation as the team sees it (what the steering flies on).
        self.seen = None
        self.layout = DEFAULT_LAYOUT if layout is None else layout
        if self.pictured:
            # where each target stands is the suite's truth: a team on its picture places the
            # targets it believes in at the task location nearest to where it believes them,
            # as on the seeded scenarios (a file of theirs flies as its seed does)
            self.layout = replace(self.layout, target_at=None)
        self.names = self.layout.names
        self.team = team_of(self.layout)
        self.radii = tuple(loiter_radius_of(airframe) for airframe in self.layout.airframes)
        self.scouts = _scouts(self.layout)
        self.log: list[Message] = []
        self.plans: list[PlanRecord] = []
        self.runs: list[ActionRun] = []
        self.current: list[ActionRun] = []
        self.knowledge = Knowledge.at_base(self.names, self.layout.base)
        self.fired = 0
        self.no_plan = False
        self.time = 0.0
        self.previous: MissionView | None = None
        self.arbiter = Arbiter(self.config.mode, self.config.veto_window, aircraft=self.names,
                               places=self.layout.place_names, targets=self.layout.target_names,
                               formations=self.layout.formations, units=self.layout.reportable,
                               pilot=self.names[0])
        self.bridge = ProposalBridge(self.arbiter)
        self.replanner = Replanner(self.config.social, self.config.plan_nodes, self.config.replan_nodes)
        self.watch = ThreatWatch()
        self.security = SecurityTracker(self.names)
        #: Evaluates what-ifs (``hut_mj.mission.whatif``; set by the runner), or ``None``.
        self.evaluator = None
        #: Makes the weapon allocation when it is not the planner's (``hut_mj.mission.allocation``;
        #: set by the runner), or ``None``; ``attack`` is what it fixed (target -> choice).
        self.allocator = None
        self.attack: dict[str, tuple[str, frozenset[str]]] = {}
        self.overrides: dict[str, Override] = {}
        self.withdrawn: set[str] = set()
        self.commands: list[Command] = []  # the operator's, waiting for their time
        self.taken: list[Command] = []
        self.received: list[Command] = []
        self._told = 0  # log messages the operator has seen
        self._checked = False  # the operator's skipped script entries logged
        self._route: set[int] = set()  # commands (by id) whose goto flies around the threats
        self._view: MissionView | None = None  # this decision's observation
        self._snapshot: MissionRun | None = None  # this run at the start of the decision (evaluations)
        self._announced: list = []  # proposals announced in this decision
        self._start_units = None  # the threats known at the start: following mode's preplanned paths
        self.scripted_losses: dict[str, float] = {}  # aircraft -> its scheduled loss event's time (the log's cause)

    # ------------------------------------------------------------------ forks

    def fork(self) -> "MissionRun":
        """A runtime that goes on from this one's state as if it were this one, without an
        operator and without an evaluator (what-if projections fly forks; nothing of this run
        changes). The plans and their problems are shared (never changed once made); every
        mutable part (the action runs, what the team knows, the operator's commands, the
        arbiter and the bridge's owners, the alerts' and security's memories) is copied."""
        other = MissionRun.__new__(MissionRun)
        other.__dict__.update(self.__dict__)
        other.operator = None
        other.evaluator = None
        other.allocator = None if self.allocator is None else self.allocator.fork()
        other.attack = dict(self.attack)
        copies = {id(run): copy.copy(run) for run in self.runs}
        other.runs = [copies[id(run)] for run in self.runs]
        other.current = [copies.get(id(run), run) for run in self.current]
        other.log = list(self.log)
        other.plans = list(self.plans)
        k = self.knowledge
        other.knowledge = Knowledge(dict(k.place_xy), dict(k.last_place), set(k.searched), set(k.identified),
                                    set(k.assessed), k.planned)
        other.overrides = {name: copy.copy(override) for name, override in self.overrides.items()}
        other.withdrawn = set(self.withdrawn)
        other.commands, other.taken, other.received = list(self.commands), list(self.taken), list(self.received)
        other.arbiter = self.arbiter.fork()
        other.bridge = self.bridge.fork(other.arbiter, lambda owner: copies.get(id(owner), owner))
        other.watch = ThreatWatch()
        other.watch.alerted = dict(self.watch.alerted)
        other.security = self.security.fork()
        other._told = len(other.log)
        other._checked = True
        other._route = set(self._route)
        other._snapshot, other._announced = None, []
        other.picture = None if self.picture is None else self.picture.fork()
        return other

    # ------------------------------------------------------------------ compatibility views

    @property
    def place_xy(self) -> dict[str, tuple[float, float]]:
        return self.knowledge.place_xy

    @property
    def last_place(self) -> dict[str, str]:
        return self.knowledge.last_place

    @property
    def replans(self) -> list[PlanRecord]:
        """The plans made after the first."""
        return self.plans[1:]

    # ------------------------------------------------------------------ one decision

    def step(self, observation, time: float) -> list[Order]:
        """One decision (the order of the module docstring).

        Args:
            observation: This copy's mission observation (``aircraft``, ``units``,
                ``status``, ...).
            time: Mission time, s (0 at the first observation).

        Returns:
            One :class:`~hut_mj.mission.orders.Order` per aircraft, in team order.
        """
        self.time = float(time)
        sensed = []
        if self.pictured:
            if self.picture is None:
                self.picture = Picture(self.seed, observation, self.config.picture, self.layout.aircraft)
            sensed = self.picture.update(observation)
            observation = self.picture.team()
        self.seen = observation
        view = MissionView(observation, self.layout)
        self._view = view
        due = getattr(self.operator, "due", None)
        if due is not None:  # an operator that answers between decisions (a person at the console)
            self.commands.extend(due(self.time))
            self.commands.sort(key=lambda c: c.time)
        evaluating = (self.evaluator is not None and self.config.evaluate and self.arbiter.mode == "mixed"
                      and self.previous is not None)
        self._snapshot = self.fork() if evaluating else None
        self._announced = []
        if self.previous is None:
            self._start_units = mission_suite.units_from_observation(view.units.array)
            self._adopt(self._plan(view, "start"))
        else:
            triggers = self._monitor(view)
            triggers += self._sensed(sensed)
            triggers += self._track(view)
            triggers += self._track_overrides(view)
            self.bridge.tick(self.time)
            self._settle()
            reported = self._take_commands(view)
            if reported:  # the pilot's reports are in the team's picture from now on
                triggers += reported
                self.seen = self.picture.team()
                view = self._view = MissionView(self.seen, self.layout)
            if triggers:
                self._replan(view, triggers)
        for _ in range(len(self.current) + 1):  # start what is ready, end what ends at once
            if not self._start_ready(view):
                break
            self._track(view, only_instant=True)
        if self.arbiter.mode == "mixed":
            self._alert(view)
        self.security.update(self.time, view.observation)
        self.previous = view
        orders = self._orders(view)
        if self._snapshot is not None:
            answers.evaluate_proposals(self, view)
        self._consult(view)
        return orders

    def finish(self, observation, time: float) -> None:
        """Read the mission's last observation (after its last decision): log what happened
        and end the actions it completes; nothing is replanned or started any more."""
        view = MissionView(observation, self.layout)
        self.time = float(time)
        if self.previous is not None:
            self._monitor(view)
            self._track(view, only_instant=True)
        self.previous = view

    def conclude(self, outcome: Message) -> None:
        """The mission is over: ``outcome`` (its figures, ``hut_mj.mission.run``) is its last
        message."""
        self.log.append(outcome)

    # ------------------------------------------------------------------ the log

    def _say(self, agent: str, kind: str, text: str, payload: Any = None, wall_seconds: float | None = None,
             **data) -> None:
        self.log.append(Message(self.time, agent, kind, text, data, payload, wall_seconds))

    def _post(self, message: Message | None) -> None:
        if message is not None:
            self.log.append(message)

    # ------------------------------------------------------------------ 1. monitor

    def _monitor(self, view: MissionView) -> list[str]:
        """What changed since the last decision (logged); returns the replan triggers."""
        attackers: dict[int, str] = {}
        for run in self.current:
            if run.status == "running" and run.action.name in WEAPONS:
                attackers.setdefault(weapon_row(run.action, self.layout), run.action.args[0])
        triggers = []
        due = {name: t for name, t in self.scripted_losses.items() if t <= self.time + 1e-9}
        for event in monitor.changes(self.previous, view, self.names, attackers, due):
            self._say(event_agent(event), "event", event.text(), payload=event, **event.data())
            if event.trigger() is not None:
                triggers.append(event.trigger())
        return triggers

    def _sensed(self, events) -> list[str]:
        """Log what the team's picture learnt (``hut_mj.mission.picture``); returns the replan
        triggers."""
        triggers = []
        for event in events:
            self._say(event_agent(event), "event", event.text(), payload=event, **event.data())
            if event.trigger() is not None:
                triggers.append(event.trigger())
        return triggers

    # ------------------------------------------------------------------ 2. action runs

    def _track(self, view: MissionView, only_instant: bool = False) -> list[str]:
        """End the running actions that end now; returns replan triggers (failures)."""
        triggers = []
        for ending in track(self.current, view, self.time, self.knowledge.place_xy, self.names, only_instant):
            sensed_before = list(self.picture.events) if self.picture is not None else []
            if (ending.learned is not None and ending.learned[0] == "identified" and self.picture is not None
                    and not self.picture.identify(self.layout.unit_row(ending.learned[1]), ending.run.action.agents[0])):
                triggers += self._sensed(self.picture.events[len(sensed_before):])  # nothing identified
                found = self.picture.events[-1]
                self._post(ending.run.close(self.time, "failed", f"{ending.learned[1]} is not there: "
                                            f"{'a decoy' if found.decoy else 'nothing'} stands at {found.place}"))
                continue
            if ending.arrived is not None:
                self.knowledge.last_place[ending.arrived[0]] = ending.arrived[1]
            if ending.learned is not None:
                self.knowledge.learn(*ending.learned)
                if ending.learned[0] == "searched" and self.picture is not None:
                    self.picture.searched(ending.learned[1], ending.run.action.agents[0])
                    triggers += self._sensed(self.picture.events[len(sensed_before):])
            self._post(ending.run.close(self.time, ending.status, ending.reason))
            if ending.trigger is not None:
                triggers.append(ending.trigger)
            if ending.learned is not None and ending.learned[0] == "identified":
                triggers += self._decoy(ending.learned[1])
        return triggers

    def _decoy(self, target: str) -> list[str]:
        """An identification shows what the target is (the scenario's truth, ``layout.decoys``):
        a decoy needs nothing more, and the plan is made again without it."""
        row = self.layout.unit_rows.get(target)
        if row is None or not self.layout.is_target(row) or not self.layout.decoys[row]:
            return []
        self.knowledge.decoys.add(target)
        self._say("team", "event", f"{target} identified: a decoy, not a critical target", target=target, decoy=True)
        return [f"{target} is a decoy"]

    def _busy(self) -> set[str]:
        busy = {a for run in self.current if run.status == "running" for a in acting(run.action)}
        return busy | set(self.overrides)

    def _start_ready(self, view: MissionView) -> bool:
        """Start the actions that are ready; under the mixed mode each is announced first and
        starts when its window passes (strikes and suppressions start at once: their launch
        is what is announced)."""
        started = False
        busy = self._busy()
        current = self.current
        for run in current:
            if run.status != "pending":
                continue
            action = run.action
            if busy.intersection(acting(action)):
                continue
            if any(self.current[d].status != "done" for d in run.deps):
                continue
            rows = [self.names.index(a) for a in action.agents]
            if not all(view.aircraft.alive[i] for i in rows):
                continue
            if view.status is not None and action.name != "return_to_base" and not all(view.link(i) for i in rows):
                continue  # no orders reach it; its flight home is its own lost-link procedure
            if not run.approved and action.name not in WEAPONS and action.name != "plan_mission":
                if run.proposal is not None or self.time < run.again:
                    continue  # announced, or vetoed and not yet announced again
                decision = self.bridge.propose(self.time, action.agents[0], "task", action.label,
                                               self._task_data(action), run)
                run.proposal = decision.proposal.id if decision.outcome == "wait" else None
                self._settle()
                if not run.approved:
                    continue
            if action.name in WEAPONS and self.allocator is not None and self.allocator.consult(self, run, view):
                if self.current is not current:
                    return True  # the allocator replanned: start from the new plan
                continue  # held for the allocation
            orbit = None
            if action.name in WEAPONS:
                station = self.knowledge.place_xy[self.knowledge.last_place[action.args[0]]]
                orbit = firing_orbit(action.name, station, view.units.position(weapon_row(action, self.layout)),
                                     mission_suite.units_from_observation(view.units.array, sams_only=True),
                                     self.radii[rows[0]])
            self._post(run.begin(self.time, view.aircraft.position(rows[0]), orbit))
            busy.update(acting(action))
            started = True
            if action.name == "fly_to" and self.arbiter.mode == "mixed":
                self._announce_path(run, view)
        return started

    def _task_data(self, action: PlannedAction) -> dict[str, Any]:
        place = destination(action) if action.name in FLIGHTS else self.knowledge.last_place[action.args[0]]
        threat = self.plans[-1].site_threat.get(place, 0.0) if self.plans else 0.0
        kind = next(k for n, k, _ in self.team if n == action.agents[0])
        return {"action": action.label, "place": place, "site_threat": float(threat), "kind": kind}

    def _announce_path(self, run: ActionRun, view: MissionView) -> None:
        """A flight whose straight leg crosses SAM cover turns away from it: announced (mixed
        mode); a veto makes it fly the straight leg."""
        sams = mission_suite.units_from_observation(view.units.array, sams_only=True)
        if not len(sams):
            return
        i = self.names.index(run.action.args[0])
        goal = self.knowledge.place_xy[destination(run.action)]
        points = straight_leg(view.aircraft.xy[i], float(view.aircraft.course[i]), goal,
                              loiter_radius(max(float(view.aircraft.airspeed[i]), 1.0)))
        tp = situation.unit_threats(points, sams)
        if not (tp > 0.0).any():
            return
        exposure = float(situation.combine(tp).sum() * LEG_STEP / TRANSIT_SPEED[self.layout.airframes[i]])  # Ts x s
        rows = mission_suite.unit_rows(view.units.array, sams_only=True)
        around = self.layout.unit_name(int(rows[int(np.argmax(tp.max(axis=0)))]))
        name = run.action.args[0]
        self.bridge.propose(self.time, name, "path", f"{name} routes around {around} on its way to {run.action.args[1]}",
                            {"around": around, "straight_exposure": exposure, "route_exposure": 0.0,
                             "goal": [float(goal[0]), float(goal[1])]}, run)
        self._settle()

    # ------------------------------------------------------------------ 3. the arbiter and the operator's commands

    def _settle(self) -> None:
        """Act on the arbiter's new decisions, in order."""
        for settled in self.bridge.settle(self.time):
            self._post(settled.message)
            if not settled.closed:
                self._announced.append(settled.decision.proposal)
            owner = settled.owner
            if not settled.closed or owner is None:
                continue
            decision = settled.decision
            if isinstance(owner, answers.Advice):
                answers.advised(self, owner, decision)
                continue
            if isinstance(owner, PlanRecord):
                if decision.outcome == "run":
                    self._adopt(owner)
                continue
            run, proposal = owner, decision.proposal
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

    def _take_commands(self, view: MissionView) -> list[str]:
        """Take the operator's commands that are due: the arbiter checks each; an accepted one
        that directs an aircraft is carried out (an ``Override``), a reallocation replans with
        its sketch, a report goes into the team's picture. Returns the reports' replan
        triggers."""
        due = [c for c in self.commands if c.time <= self.time + 1e-9]
        self.commands = [c for c in self.commands if c.time > self.time + 1e-9]
        triggers: list[str] = []
        for command in due:
            self.received.append(replace(command, time=self.time))
            if (self._snapshot is not None and "command" in self.config.evaluate and command.kind in ADVISED
                    and answers.evaluate_command(self, command, view)):
                self._snapshot.commands = [c for c in self._snapshot.commands if c is not command]
                self._settle()
                continue  # held for the operator's answer to the team's advice, or rejected
            triggers += self._carry_out(command, view)
            self._settle()
        return triggers

    def _carry_out(self, command: Command, view: MissionView, record: PlanRecord | None = None) -> list[str]:
        """The arbiter checks a command; an accepted one that directs an aircraft is carried
        out (an ``Override``), a reallocation adopts its completion (``record``, when the
        evaluation made it already), a report joins the team's picture (its replan triggers are
        returned)."""
        decision = self.bridge.command(command, directed=set(self.overrides))
        self._say(command.source, "command", f"{command.kind} from the {command.source}: "
                  f"{decision.outcome} ({decision.reason})", payload=decision, command=command.to_dict(),
                  outcome=decision.outcome)
        if decision.outcome != "accepted":
            return []
        self.taken.append(command)
        if command.kind == "resume":
            del self.overrides[command.aircraft]
            self._say(command.aircraft, "finish", f"{command.aircraft} drops the operator's "
                      "command and resumes its plan", payload=command, command=command.to_dict())
        elif command.kind in DIRECTING:
            self._direct(command, view)
        elif command.kind in REALLOCATING:
            self._reallocate(command, view, record)
        elif command.kind == "report":
            if self.picture is None:
                self._say(command.source, "finish", f"{command.unit}: the team sees the ground truth already",
                          command=command.to_dict())
                return []
            return self._sensed([self.picture.report(self.layout.unit_row(command.unit), (float(command.x), float(command.y)))])
        return []

    def _reallocate(self, command: Command, view: MissionView, record: PlanRecord | None) -> None:
        """Adopt the completion of an accepted reallocation (said why not when there is none)."""
        reason = None
        if record is None:
            record, reason = answers.completion(self, command, view)
        if record is None:
            self._say(command.source, "fail", f"the {command.source}'s {command.kind} cannot be done: {reason}",
                      command=command.to_dict(), reason=reason)
            return
        self._adopt(record)

    def _direct(self, command: Command, view: MissionView) -> None:
        """An aircraft carries out an operator's command: what it was doing waits (the pilot's
        next ``fly`` command changes the setpoints it flies by hand)."""
        name = command.aircraft
        i = self.names.index(name)
        here = view.aircraft.position(i)
        flying = self.overrides.get(name)
        if command.kind == "fly" and flying is not None and flying.command.kind == "fly":
            flying.command = command
            return
        for run in self.current:
            if run.status == "running" and name in acting(run.action):
                self._post(run.interrupt(self.time, name, command.kind))
        point, missiles = here, 0
        if command.kind == "goto":
            point = (float(command.x), float(command.y))
        elif command.kind == "return":
            point = self.knowledge.place_xy[BASE]
            self.withdrawn.add(name)
        elif command.kind == "search":
            point = self.knowledge.place_xy.get(command.place, here)
        elif command.kind == "strike":
            row = self.layout.unit_row(command.target)
            station = self.knowledge.place_xy[self.knowledge.last_place[name]]
            point = firing_orbit("strike", station, view.units.position(row),
                                 mission_suite.units_from_observation(view.units.array, sams_only=True), self.radii[i])
            kind = int(view.units.kind[row])  # a critical target, or a SAM site (an agent's option)
            missiles = max(1, mission_suite.HITS_TO_DESTROY[kind] - int(view.units.hits[row]))
        self.overrides[name] = Override(command, self.time, point, here, missiles=missiles,
                                        routed=id(command) in self._route)
        self._say(name, "start", f"{name} starts the operator's {command.kind}", payload=command,
                  command=command.to_dict())

    def _track_overrides(self, view: MissionView) -> list[str]:
        """End the operator's commands that are done; returns replan triggers."""
        triggers = []
        for name, override in list(self.overrides.items()):
            i = self.names.index(name)
            if not done(override, i, view, self.time, at_place_of(self.layout.airframes[i])):
                continue
            command = override.command
            if command.kind == "search" and override.on_station is not None:
                self.knowledge.searched.add(command.place)
                if self.picture is not None:
                    before = len(self.picture.events)
                    self.picture.searched(command.place, name)
                    triggers += self._sensed(self.picture.events[before:])
            del self.overrides[name]
            if command.kind == "return":
                self.knowledge.last_place[name] = BASE
            self._say(name, "finish", f"{name} finished the operator's {command.kind}", payload=command,
                      command=command.to_dict())
            if self.arbiter.mode != "following" and command.kind in REPLAN_AFTER:
                triggers.append(f"the operator's {command.kind} of {name} done")
        return triggers

    @property
    def pictured(self) -> bool:
        """Whether the team flies on its picture of the enemy (``hut_mj.mission.picture``): with
        the picture on and the seeded scenarios' enemy rows, whatever the team (the picture
        reads those rows; a scenario of other enemy rows is flown on the ground truth)."""
        return self.config.picture.enabled and self.layout.seeded_enemy()

    # ------------------------------------------------------------------ 4. planning

    def _plan(self, view: MissionView, trigger: str) -> PlanRecord:
        """A plan from now, on what the team knows, in every mode (following mode's UAVs then
        keep it: only the operator's commands change it)."""
        return self.replanner.plan(view, self.time, trigger, self.knowledge, self.names,
                                   directed=set(self.overrides), withdrawn=self.withdrawn, first=not self.plans,
                                   attack=self.attack)

    def _replan(self, view: MissionView, triggers: Sequence[str]) -> None:
        """Replan after ``triggers``, as the mode allows: at once (autonomous), announced with a
        veto window (mixed: the current plan runs on meanwhile), or not at all (following: the
        UAVs keep the plan; only the operator's commands change what they do)."""
        trigger = "; ".join(triggers)
        if self.arbiter.mode == "following":
            self.bridge.propose(self.time, "team", "replan", f"replan after {trigger}", {"trigger": trigger}, None)
            self._settle()
            return
        record = self._plan(view, trigger)
        if self.arbiter.mode == "autonomous" or record.result is None:
            self._adopt(record)
            return
        workable = not self.no_plan and all(part.endswith(WORKABLE_AFTER) for part in triggers)
        self.bridge.propose(self.time, "team", "replan", f"new plan after {trigger}",
                            {"trigger": trigger, "changes": changes(self.current, record.plan, self.names),
                             "cost": record.plan.cost.total, "makespan": record.plan.makespan,
                             "new_end": self.time + record.plan.makespan, "current_end": self._expected_end(),
                             "current_workable": workable}, record)
        self._settle()

    def _expected_end(self) -> float | None:
        """When the current plan should end: its planned end, late by as much as its latest
        started action started late (``None`` without a plan)."""
        live = [run for run in self.current if run.live]
        if not live:
            return None
        slip = max([0.0] + [run.start - run.planned_start for run in self.current if run.start is not None])
        return float(max(run.planned_end for run in live) + slip)

    def _adopt(self, record: PlanRecord) -> None:
        """Fly ``record``'s plan from now: what runs of the current plan is abandoned."""
        for run in self.current:
            if run.status == "running":
                self._post(run.close(self.time, "abandoned", "replanned"))
            elif run.status == "pending":
                run.drop("replanned")
        self.plans.append(record)
        for target in record.dropped:  # an allocation no plan could keep any more
            self.attack.pop(target, None)
        number = len(self.plans) - 1
        kind = "plan" if number == 0 else "replan"
        self.knowledge.place_xy.update(record.places)
        if record.result is None:
            self.no_plan = True
            self.current = []
            self._say("planner", kind, f"no plan after {record.trigger}: {record.error.splitlines()[0]}; the team "
                      "flies home", payload=record, wall_seconds=record.seconds, trigger=record.trigger,
                      error=record.error)
            return
        result = record.result
        plan = result.best
        deps = dependencies(plan)
        self.current = [ActionRun(number, action, self.time, deps[action.index],
                                  missiles_of(action, record.missiles_needed))
                        for action in plan.actions]
        self.runs.extend(self.current)
        self.no_plan = False
        made = "" if record.time == self.time else f" (made at t={record.time:g} s)"
        self._say("planner", kind,
                  f"{'planned' if number == 0 else 'replanned after ' + record.trigger}: {len(plan.actions)} actions, "
                  f"makespan {plan.makespan:.0f} s, cost {plan.cost.total:.2f}, {result.stats.nodes_expanded} nodes"
                  + ("" if result.optimal else " (best within the node bound)") + made,
                  payload=record, wall_seconds=record.seconds, trigger=record.trigger,
                  nodes=result.stats.nodes_expanded, optimal=result.optimal, makespan=plan.makespan,
                  cost=plan.cost.total, plan=number)

    # ------------------------------------------------------------------ 6. alerts

    def _accepted(self, name: str, i: int, view: MissionView) -> tuple[float, bool]:
        sams = self.plans[-1].sams if self.plans else None
        return accepted_threat(name, i, view, self.current, self.overrides, sams, self.knowledge.place_xy,
                               self.knowledge.last_place, self.radii[i])

    def accepted_threat(self, name: str, observation) -> tuple[float, bool]:
        """The SAM threat Ts the plan accepted for ``name`` now, and whether it is on its
        station (``hut_mj.mission.alerts.accepted_threat``)."""
        return self._accepted(name, self.names.index(name), MissionView(observation, self.layout))

    def _alert(self, view: MissionView) -> None:
        alerts = self.watch.check(self.time, view, self.names, lambda name, i: self._accepted(name, i, view),
                                  lambda name: straight_goal(name, self.current, self.overrides,
                                                             self.knowledge.place_xy))
        for alert in alerts:
            self._say(alert.aircraft, "alert", ThreatWatch.text(alert), payload=alert, **alert.to_dict())

    # ------------------------------------------------------------------ 7. orders

    def _order_context(self) -> OrderContext:
        doing: dict[str, ActionRun] = {}
        for run in self.current:
            if run.status == "running":
                for agent in acting(run.action):
                    doing[agent] = run
        return OrderContext(self.time, self.copy, self.names, self.scouts, doing, self.overrides,
                            self.knowledge.place_xy, self.knowledge.last_place, self.no_plan,
                            self._start_units if self.arbiter.mode == "following" else None, self.radii)

    def _orders(self, view: MissionView) -> list[Order]:
        """Every aircraft's order (the pure policy); its launches go to the arbiter, its shots
        are recorded."""
        orders = []
        context = self._order_context()
        for i in range(len(self.names)):
            order, intent = order_for(i, context, view)
            if intent is not None and intent.kind == "launch":
                self._propose_launch(intent)  # may clear it at once (autonomous mode)
                order, intent = order_for(i, context, view)
                if intent is not None and intent.kind == "launch":
                    intent = None  # announced: it waits for its window or its authorisation
            if intent is not None:
                self._record(intent)
            orders.append(order)
        return orders

    def _propose_launch(self, intent: Intent) -> None:
        run, shot = intent.run, intent.shot
        missiles = run.missiles - run.fired
        decision = self.bridge.propose(self.time, shot.aircraft, "launch",
                                       f"{shot.aircraft} fires {missiles} missile(s) at {shot.unit}",
                                       {"target": shot.unit, "distance": shot.distance, "p_hit": intent.p_hit,
                                        "missiles": missiles}, run)
        run.proposal = decision.proposal.id if decision.outcome == "wait" else None
        self._settle()

    def _record(self, intent: Intent) -> None:
        shot = intent.shot
        owner = intent.run if intent.run is not None else intent.override
        owner.fired += 1
        self.fired += 1
        by_command = intent.run is None
        self._say(shot.aircraft, "fire", f"{shot.aircraft} fires at {shot.unit} from {shot.distance:.0f} m"
                  + (" (operator's command)" if by_command else ""), payload=shot, **shot.to_dict())

    # ------------------------------------------------------------------ 8. the operator

    def display(self, observation) -> Display:
        """What the operator sees now (``hut_mj.mission.display``): the team's state on the
        pilot's picture (the team's, and the off-board feed's sites: ``hut_mj.mission.picture``)
        when there is one, ``observation``'s otherwise."""
        view = MissionView(observation, self.layout)
        team_threats = None
        if self.picture is not None:
            team_threats = mission_suite.units_from_observation(view.units.array)
            view = MissionView(self.picture.pilot(self.time), self.layout)
        return build_display(self.time, self.arbiter.mode, view, self.team, self.current, self.overrides,
                             self.security.now, self.knowledge.last_place, self.knowledge.place_xy,
                             self.arbiter.pending(), team_threats=team_threats,
                             unknown=self.picture.discrepancies(self.time) if self.picture is not None else {})

    def _consult(self, view: MissionView) -> None:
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
        for command in self.operator.observe(self.time, messages, self.display(view)):
            self.commands.append(command)
        self.commands.sort(key=lambda c: c.time)
