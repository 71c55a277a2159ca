"""Replanning from a changed state, keeping what has already been done.

At time ``t`` an event is observed (an aircraft lost, a communication failure, a target found
already destroyed, ...), given as :class:`~planner.problem.StateChange` objects. The previous
plan's actions that started before ``t`` are kept (those of lost agents that had not finished
are dropped: they never complete), the state is rebuilt by executing them with the changes
applied at ``t``, and the top task is planned again from there. Methods' goals make the parts
already achieved decompose to nothing, so only the remaining work is planned; no new action
starts before ``t``. The result's plans contain the kept actions (``executed=True``) followed
by the new ones, scored as a whole.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import replace

from planner.plan import CausalLink, Plan, PlannedAction
from planner.problem import Key, Problem, StateChange, StateView, StateWriter, WorldState
from planner.search import Planner, PlanningResult, Prefix, SearchConfig
from planner.social import SocialRule

_EPSILON = 1e-9


def kept_actions(previous: Plan, at_time: float, lost_agents: Iterable[str] = ()) -> list[PlannedAction]:
    """The actions of a plan that count as done (or committed) at ``at_time``.

    Args:
        previous: The plan being executed.
        at_time: When the event is observed.
        lost_agents: Agents whose unfinished actions do not complete.

    Returns:
        The kept actions, in their original order.
    """
    lost = set(lost_agents)
    kept = []
    for action in previous.actions:
        if action.start >= at_time - _EPSILON:
            continue
        if action.end > at_time + _EPSILON and lost.intersection(action.agents):
            continue
        kept.append(action)
    return kept


def build_prefix(
    problem: Problem,
    previous: Plan,
    at_time: float,
    changes: Sequence[StateChange],
    lost_agents: Iterable[str],
    rules: Sequence[SocialRule],
) -> Prefix:
    """Execute the kept actions with the changes applied at ``at_time``.

    Args:
        problem: The problem.
        previous: The plan being executed.
        at_time: When the changes happen.
        changes: Observed changes.
        lost_agents: Agents whose unfinished actions do not complete.
        rules: Social rules (monotone ones are scored on the kept actions).

    Returns:
        The prefix the new search starts from.
    """
    domain = problem.domain.compile()
    schema = problem.schema()
    kept = kept_actions(previous, at_time, lost_agents)
    renumber = {action.index: position for position, action in enumerate(kept)}
    actions = [
        replace(action, index=renumber[action.index], task_id=-1, executed=True) for action in kept
    ]
    links = [
        CausalLink(renumber[l.producer], renumber[l.consumer], l.facts, l.crosses_agents)
        for l in previous.links
        if l.producer in renumber and l.consumer in renumber
    ]
    dynamic = dict(problem.initial_state().dynamic)
    times: dict[Key, tuple[int, float, float, tuple[str, ...]]] = {}
    events: list[tuple[float, int, int]] = []
    for action in actions:
        events.append((action.end, 1, action.index))
    events.append((at_time, 0, -1))  # the observed changes, before actions ending later
    events.sort()
    for time, kind, index in events:
        if index < 0:
            writer = StateWriter(schema, dynamic, None, set())
            for change in changes:
                change.apply(writer)
            continue
        action = actions[index]
        compiled = domain.actions[action.name]
        binding = dict(zip(compiled.params, action.args))
        reads: set[Key] = set()
        view = StateView(schema, dynamic, reads)
        for condition in compiled.preconditions:
            condition.holds(view, binding)
        writes: set[Key] = set()
        writer = StateWriter(schema, dynamic, reads, writes)
        for effect in compiled.effects:
            effect.apply(writer, binding)
        for key in reads - writes:
            record = times.get(key, (-1, 0.0, 0.0, ()))
            times[key] = (record[0], record[1], max(record[2], action.end), record[3])
        for key in writes:
            times[key] = (action.index, action.end, action.end, action.agents)
    tracks = {agent: (0.0, 0, ()) for agent in schema.agents}
    history = max((rule.history for rule in rules), default=0)
    for action in sorted(actions, key=lambda a: (a.start, a.index)):
        for agent in action.agents:
            end, count, recent = tracks[agent]
            tracks[agent] = (max(end, action.end), count + 1, (recent + (action,))[-history:] if history else ())
    prefix_plan = Plan(actions=actions, links=links, tree={}, root=-1, agents=schema.agents)
    penalties = tuple(rule.final(prefix_plan) for rule in rules if rule.monotone)
    return Prefix(
        actions=actions,
        links=links,
        release_time=at_time,
        state=WorldState(schema, dynamic),
        times=times,
        tracks=tracks,
        penalties=penalties,
        cost=sum(action.cost for action in actions),
    )


def replan(
    problem: Problem,
    previous: Plan,
    at_time: float,
    changes: Sequence[StateChange],
    lost_agents: Iterable[str] = (),
    config: SearchConfig | None = None,
) -> PlanningResult:
    """Plan again after an event, keeping the actions already done.

    Args:
        problem: The problem the previous plan was made for.
        previous: The plan being executed.
        at_time: When the event is observed (no new action starts earlier).
        changes: The state changes the event made.
        lost_agents: Agents whose unfinished actions do not complete.
        config: Search configuration.

    Returns:
        The new result; each plan starts with the kept actions (``executed=True``).

    Raises:
        NoPlanFoundError: When the remaining mission cannot be planned.
    """
    planner = Planner(problem, config)
    prefix = build_prefix(problem, previous, at_time, changes, lost_agents, planner.rules)
    return planner.plan(prefix)
