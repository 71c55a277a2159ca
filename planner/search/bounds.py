"""Bounds and pruning: the admissible lower bounds of pending tasks (static, dynamic and
agenda-wide, the makespan still to come), the stream entries tasks can still add, and the test
that prunes a node against the k-th best plan's cost."""

from __future__ import annotations

import math
from typing import Any

from planner.compiled import CompiledDomain
from planner.problem import Key, Problem, StateSchema, StateView
from planner.search.nodes import Node, Pending
from planner.social import Makespan, SocialRule

_TOLERANCE = 1e-9


class BoundsMixin:
    """The planner's lower bounds and its pruning test.

    A mixin of :class:`~planner.search.Planner` rather than a component: the search's hooks
    (``_agenda_value``, overridden to observe the bound) and its bound tables are the
    planner's own attributes. :meth:`_init_bounds` sets them up from the attributes below.
    """

    problem: Problem
    domain: CompiledDomain
    schema: StateSchema
    rules: list[SocialRule]
    monotone: list[SocialRule]

    def _init_bounds(self, lower_bounds: bool, optimise: bool, ordered: bool) -> None:
        """Prepare the bounds.

        Args:
            lower_bounds: Whether the domain's bounds and the rules' partial bounds are used.
            optimise: Whether the search optimises (the agenda and makespan bounds only prune).
            ordered: Whether the agenda is processed in order (``interleaving="leftmost"``).
        """
        self.dynamic_tasks = frozenset(
            name for name, task in self.domain.tasks.items() if task.source.dynamic_bound and lower_bounds
        )
        # Only for pruning: the first-plan search leaves it out.
        domain = self.problem.domain
        agenda_bound = domain.agenda_bound if lower_bounds and optimise else None
        self._agenda_bound = None if agenda_bound is None else agenda_bound[0]
        self._agenda_covers = frozenset() if agenda_bound is None else agenda_bound[1]
        makespan_rules = [rule for rule in self.monotone if isinstance(rule, Makespan) and rule.names is None]
        self._makespan_bound = domain.makespan_bound if makespan_rules and lower_bounds and optimise else None
        self._makespan_weight = sum(rule.weight for rule in makespan_rules)
        self._ordered = ordered
        self._prepare_bounds(lower_bounds)
        self.partial_rules = [
            rule for rule in self.rules
            if lower_bounds and not rule.monotone and type(rule).partial_bound is not SocialRule.partial_bound
        ]
        self._effort = self._prepare_efforts()
        self._partial_memo: dict[tuple[tuple[int, ...], float], float] = {}

    def _prepare_bounds(self, enabled: bool) -> None:
        """For every task name: whether it is an action, and how to compute its lower bound
        (``None`` when it is always 0)."""
        self._is_action: dict[str, bool] = {name: True for name in self.domain.actions}
        self._bound_of: dict[str, tuple[tuple[str, ...], Any] | None] = {}
        for name, action in self.domain.actions.items():
            source = action.source
            zero = source.min_cost in (None, 0, 0.0) and not (isinstance(source.cost, (int, float)) and source.cost)
            covered = name in self._agenda_covers  # counted once by the agenda bound instead
            self._bound_of[name] = None if zero or covered or not enabled else (action.params, action.min_cost)
        for name, task in self.domain.tasks.items():
            self._is_action[name] = False
            zero = task.source.lower_bound in (None, 0, 0.0) or name in self.dynamic_tasks
            self._bound_of[name] = None if zero or not enabled else (task.params, task.lower_bound)

    def _prepare_efforts(self) -> dict[str, float]:
        """Upper bound, per task name, on the stream entries a task can still add (an action
        adds one per agent; ForEach repeats count every entity of the member type; recursive
        tasks are unbounded). Used by the partial bounds of non-monotone rules."""
        efforts: dict[str, float] = {}
        visiting: set[str] = set()

        def effort(name: str) -> float:
            if name in self.domain.actions:
                efforts[name] = float(len(self.domain.actions[name].agents))
                return efforts[name]
            if name in efforts:
                return efforts[name]
            if name in visiting:
                return math.inf
            visiting.add(name)
            best = 0.0
            for method in self.domain.tasks[name].methods:
                total = 0.0
                for template in method.subtasks:
                    repeat = 1.0
                    if template.foreach is not None:
                        over = template.foreach[1]
                        member_type = over if isinstance(over, str) else over.value_type
                        repeat = float(len(self.schema.by_type[member_type])) if member_type in self.schema.by_type else math.inf
                    total += repeat * effort(template.task)
                best = max(best, total)
            visiting.discard(name)
            efforts[name] = best
            return best

        for name in list(self.domain.actions) + list(self.domain.tasks):
            effort(name)
        return efforts

    def _effort_of(self, agenda: tuple[Pending, ...]) -> float:
        return sum(self._effort[pending.name] for pending in agenda)

    def _prunable(self, node: Node, bound: float) -> bool:
        """Whether ``node`` cannot lead to a plan cheaper than ``bound``."""
        cheap = node.g + node.h + node.hd + node.social
        if cheap >= bound - _TOLERANCE:
            return True
        ha = node.ha
        if ha is None:  # computed lazily: nodes the cheaper terms prune never need it
            ha = node.ha = self._agenda_value(node)
        cheap += ha
        if cheap >= bound - _TOLERANCE:
            return True
        if not self.partial_rules or bound == math.inf:
            return False
        extra = node.extra
        if extra is None:
            tracks = node.tracks
            key = (tuple([tracks[agent][1] for agent in self.schema.agents]), node.effort)
            extra = self._partial_memo.get(key)
            if extra is None:
                # The partial bounds are pure functions of (counts, remaining): memoised.
                counts = list(key[0])
                extra = sum(rule.weight * rule.partial_bound(counts, node.effort) for rule in self.partial_rules)
                self._partial_memo[key] = extra
            node.extra = extra
        return cheap + extra >= bound - _TOLERANCE

    def _lower_bound(self, name: str, args: tuple[Any, ...], view: StateView) -> float:
        bounder = self._bound_of[name]
        if bounder is None:
            return 0.0
        params, function = bounder
        return float(function(view, dict(zip(params, args))))

    def _agenda_value(self, node: Node) -> float:
        """The domain's agenda bound on ``node`` (``Domain.set_agenda_bound``) plus the makespan
        still to come (``Domain.set_makespan_bound``, times the makespan rule's weight); 0
        without them. It depends on the whole agenda, so it is computed on every node."""
        value = 0.0
        if self._agenda_bound is not None:
            value = float(self._agenda_bound(StateView(self.schema, node.dynamic), node.agenda, self._ordered))
        if self._makespan_bound is not None:
            ends = {agent: track[0] for agent, track in node.tracks.items()}
            now = max(ends.values(), default=0.0)
            bound = float(self._makespan_bound(StateView(self.schema, node.dynamic), node.agenda, self._ordered, ends))
            if bound > now:
                value += self._makespan_weight * (bound - now)
        return value

    def _dynamic_bound(self, node: Node) -> float:
        """Sum of the re-evaluated bounds of the node's dynamic-bound tasks; also records in
        ``node.hd_reads`` the facts they read, so a child whose action writes none of them can
        reuse the sum."""
        node.hd_reads = frozenset()
        if not self.dynamic_tasks:
            return 0.0
        reads: set[Key] = set()
        view = None
        total = 0.0
        for pending in node.agenda:
            if pending.name in self.dynamic_tasks:
                if view is None:
                    view = StateView(self.schema, node.dynamic, reads)
                task = self.domain.tasks[pending.name]
                total += float(task.lower_bound(view, dict(zip(task.params, pending.args))))
        node.hd_reads = frozenset(reads)
        return total
