"""The search: decompose the top task into a plan tree and timed per-agent action streams.

The planner is a forward, state-based HTN search in the style of HATP and SHOP:

* The pending task network is kept in a canonical order (the tree position of each task,
  with subtasks in the topological order of their method's ordering). With
  ``interleaving="leftmost"`` (default) the search always processes the first pending task,
  which is always ready, so the state evolves along one linearisation of the network, as in a
  totally ordered HTN planner; ``interleaving="any"`` branches over every ready task.
* Actions are *scheduled* while they are applied: an action starts when its agents are free,
  its ordering predecessors are done, the facts it reads have been written (causal links) and
  earlier readers and writers of the facts it writes have finished. Agents therefore work in
  parallel wherever links and orderings allow.
* The objective is action cost plus weighted social-rule penalties. Depth-first branch and
  bound keeps the ``k`` best complete plans; a partial plan is pruned when its action cost,
  its monotone penalties so far, the admissible lower bounds of its pending tasks and the
  partial bounds of non-monotone rules reach the k-th best total. Forced steps (one
  successor) are followed before siblings are compared, and children are explored cheapest
  bound first. ``optimise=False`` returns the first plan in declaration order instead (what
  GTPyhop does).
* Interchangeable units declared in the problem (``Problem.declare_interchangeable``) are
  explored once while swapping them provably leaves the search state unchanged.
* The search stops at ``max_nodes`` expansions or ``time_limit_s`` seconds (anytime: the best
  plans found so far are returned, marked not proved optimal; if no plan was found by then, the
  first plan in declaration order is returned).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple

from planner.errors import (
    DomainError,
    FailedAttempt,
    NoApplicableDecompositionError,
    NoPlanFoundError,
    SearchFailure,
)
from planner.lang import CompiledAction, CompiledDomain, CompiledMethod, CompiledTask, CompiledTerm
from planner.plan import CausalLink, Plan, PlannedAction, TreeNode, fill_tree_agents, format_call
from planner.problem import Key, Problem, StateChange, StateSchema, StateView, StateWriter, WorldState
from planner.social import Makespan, SocialRule, SocialRules, StepContext, score_plan

_INFINITY = math.inf
_TOLERANCE = 1e-9
#: Least node budget of the first-plan search run when a bound stops the optimisation early.
_FALLBACK_NODES = 10_000


@dataclass
class SearchConfig:
    """How to search.

    Attributes:
        social: Social-rule weights (or an explicit list of rules).
        k_best: How many best plans to return.
        optimise: ``True``: branch and bound for the least total cost; ``False``: the first
            plan found, in declaration order (no optimisation).
        max_nodes: Bound on node expansions (``None``: unbounded). Deterministic.
        time_limit_s: Bound on wall-clock seconds (``None``: unbounded). Not deterministic.
        interleaving: ``"leftmost"`` or ``"any"`` (see the module docstring).
        symmetry_pruning: Explore interchangeable units once while they are interchangeable.
        lower_bounds: Use the domain's lower bounds (``Task.lower_bound``, ``Action.min_cost``)
            and the rules' partial bounds for pruning; switch off to check that a domain's
            bounds are admissible (the optimum must not change, only the effort).
    """

    social: SocialRules | list[SocialRule] = field(default_factory=SocialRules)
    k_best: int = 1
    optimise: bool = True
    max_nodes: int | None = 100_000
    time_limit_s: float | None = None
    interleaving: Literal["leftmost", "any"] = "leftmost"
    symmetry_pruning: bool = True
    lower_bounds: bool = True

    def rules(self) -> list[SocialRule]:
        """The social-rule objects this configuration uses."""
        if isinstance(self.social, SocialRules):
            return self.social.rules()
        return list(self.social)


@dataclass
class SearchStats:
    """What the search did.

    Attributes:
        nodes_expanded: Tasks processed (decompositions and action applications tried).
        nodes_generated: Child nodes created.
        nodes_pruned: Nodes cut by the bound.
        symmetric_skipped: Bindings skipped as symmetric to an explored one.
        plans_found: Complete plans reached.
        seconds: Wall-clock time.
        exhausted: Whether the whole space was explored (the plans are then proved the best).
        limit_reached: ``"nodes"``, ``"time"`` or ``None``.
        fallback_first_plan: Whether the bound stopped the optimisation before any plan and
            the first plan in declaration order was returned instead.
    """

    nodes_expanded: int = 0
    nodes_generated: int = 0
    nodes_pruned: int = 0
    symmetric_skipped: int = 0
    plans_found: int = 0
    seconds: float = 0.0
    exhausted: bool = False
    limit_reached: str | None = None
    fallback_first_plan: bool = False

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready data."""
        return dict(self.__dict__)


@dataclass
class PlanningResult:
    """The outcome of a search.

    Attributes:
        plans: The best plans, cheapest first (``plans[0]`` is the best).
        stats: Search statistics.
        optimal: Whether ``plans[0]`` is proved least-cost (search exhausted while optimising).
        rules: The social rules plans were scored with.
    """

    plans: list[Plan]
    stats: SearchStats
    optimal: bool
    rules: list[SocialRule]

    @property
    def best(self) -> Plan:
        """The best plan."""
        return self.plans[0]


# --------------------------------------------------------------------------------------------
# Search-node data
# --------------------------------------------------------------------------------------------


class _Pending:
    """A task instance waiting in the network (immutable once created)."""

    __slots__ = ("id", "key", "name", "args", "preds", "not_before", "lb", "is_action")

    def __init__(
        self,
        id: int,  # noqa: A002
        key: tuple[int, ...],
        name: str,
        args: tuple[Any, ...],
        preds: frozenset[int],
        not_before: float,
        lb: float,
        is_action: bool,
    ) -> None:
        self.id = id
        self.key = key
        self.name = name
        self.args = args
        self.preds = preds
        self.not_before = not_before
        self.lb = lb
        self.is_action = is_action

    def replace(self, preds: frozenset[int], not_before: float) -> "_Pending":
        return _Pending(self.id, self.key, self.name, self.args, preds, not_before, self.lb, self.is_action)


# An agent's stream so far, as a tuple ``(end, count, recent)``: when it is free, how many
# actions it has, its latest actions (as many as the social rules look back).
_Track = tuple[float, int, tuple[PlannedAction, ...]]

# Timing of one dynamic fact, as a tuple ``(writer, writer_end, readers_end, writer_agents)``:
# index of its last writer (-1: the initial state), when that write ended, when the last reader
# since then ends, and the writer's agents.
_AttrTime = tuple[int, float, float, tuple[str, ...]]


class _Decomposition(NamedTuple):
    """Trail record of a decomposition (or of a goal found already achieved).

    A named tuple (cheap to create on every decomposition); action records on the trail are
    plain ``(planned, links)`` tuples, which ``isinstance(record, _Decomposition)`` tells apart.
    """

    task_id: int
    method: tuple[str, tuple[tuple[str, Any], ...]] | None
    children: tuple[int, ...]
    ordering: tuple[tuple[int, int], ...]
    names: tuple[tuple[str, tuple[Any, ...]], ...]


class _Node:
    """A search node: state, pending network, schedule, costs and the trail to the root."""

    __slots__ = (
        "dynamic", "agenda", "tracks", "times", "g", "penalties", "social", "h", "hd", "hd_reads", "ha",
        "trail", "n_actions", "next_id", "depth", "cache", "expanded", "effort", "extra",
    )

    def __init__(self) -> None:
        self.cache: dict[Any, Any] | None = None
        self.expanded: list["_Node"] | None = None
        self.extra: float | None = None  # partial bounds of non-monotone rules, once computed
        self.ha: float | None = None  # the domain's agenda bound, once computed (see _prunable)

    def bound(self) -> float:
        """Action cost so far + weighted monotone penalties so far + pending lower bounds."""
        return self.g + self.h + self.hd + (self.ha or 0.0) + self.social


# --------------------------------------------------------------------------------------------
# Planner
# --------------------------------------------------------------------------------------------


@dataclass
class Prefix:
    """Actions already done before this search (kept when replanning).

    Attributes:
        actions: The kept actions with their times (``executed=True``).
        links: Causal links among them.
        release_time: No new action starts before this time.
        state: The state after the kept actions and the observed changes.
        times: Fact timings after the kept actions.
        tracks: Agent streams after the kept actions.
        penalties: Monotone social penalties of the kept actions.
        cost: Action cost of the kept actions.
    """

    actions: list[PlannedAction]
    links: list[CausalLink]
    release_time: float
    state: WorldState
    times: dict[Key, _AttrTime]
    tracks: dict[str, _Track]
    penalties: tuple[float, ...]
    cost: float


class Planner:
    """Plans a problem.

    Args:
        problem: The problem (with its top task set).
        config: Search configuration.
    """

    def __init__(self, problem: Problem, config: SearchConfig | None = None) -> None:
        if problem.task is None:
            raise DomainError(f"problem {problem.name!r} has no top task: call Problem.set_task(...)")
        self.problem = problem
        self.config = config or SearchConfig()
        if self.config.k_best < 1:
            raise DomainError(f"k_best must be >= 1, got {self.config.k_best}")
        if self.config.interleaving not in ("leftmost", "any"):
            raise DomainError(f"interleaving must be 'leftmost' or 'any', got {self.config.interleaving!r}")
        self.domain: CompiledDomain = problem.domain.compile()
        self.schema: StateSchema = problem.schema()
        self.ia = problem.ia_table
        if self.ia is not None:
            self.ia.check_against(self.domain)
        self.rules = self.config.rules()
        self.monotone = [rule for rule in self.rules if rule.monotone]
        self.weights = [rule.weight for rule in self.monotone]
        self.history = max((rule.history for rule in self.rules), default=0)
        self.dynamic_tasks = frozenset(
            name for name, task in self.domain.tasks.items() if task.source.dynamic_bound and self.config.lower_bounds
        )
        # Only for pruning: the first-plan search leaves it out.
        agenda_bound = problem.domain.agenda_bound if self.config.lower_bounds and self.config.optimise else None
        self._agenda_bound = None if agenda_bound is None else agenda_bound[0]
        self._agenda_covers = frozenset() if agenda_bound is None else agenda_bound[1]
        makespan_rules = [rule for rule in self.monotone if isinstance(rule, Makespan) and rule.names is None]
        self._makespan_bound = (
            problem.domain.makespan_bound if makespan_rules and self.config.lower_bounds and self.config.optimise else None
        )
        self._makespan_weight = sum(rule.weight for rule in makespan_rules)
        self._ordered = self.config.interleaving == "leftmost"  # the agenda is processed in order
        self._prepare_bounds()
        self._goals = self._prepare_goals()
        self.partial_rules = [
            rule for rule in self.rules
            if self.config.lower_bounds and not rule.monotone and type(rule).partial_bound is not SocialRule.partial_bound
        ]
        self._effort = self._prepare_efforts()
        self._partial_memo: dict[tuple[tuple[int, ...], float], float] = {}
        self._fact_names: dict[Key, str] = {}
        self._ia_cache: dict[tuple[Any, ...], str | None] | None = (
            {} if self.ia is not None and self._ia_depends_on_static_facts() else None
        )
        self.symmetry = _Symmetry(problem, self.schema) if (
            self.config.symmetry_pruning
            and problem.interchangeable
            and all(rule.permutation_invariant for rule in self.rules)
        ) else None

    def _ia_depends_on_static_facts(self) -> bool:
        attribute = self.ia.member_attribute
        if attribute is None:
            return True
        for entity_type in self.domain.types.values():
            spec = entity_type.attributes.get(attribute)
            if entity_type.is_agent and spec is not None and not spec.static:
                return False
        return True

    # -- public ----------------------------------------------------------------------------

    def plan(self, prefix: Prefix | None = None) -> PlanningResult:
        """Search for the best plans.

        Args:
            prefix: Actions already executed (for replanning), or ``None``.

        Returns:
            The result with up to ``k_best`` plans.

        Raises:
            NoApplicableDecompositionError: When the deepest failure is a compound task with no
                applicable method.
            NoPlanFoundError: When no plan exists (or none was found within the bounds).
        """
        started = time.perf_counter()
        self._stats = SearchStats()
        self._failure_records: list[tuple[Any, ...]] = []
        self._failure_depth = -1
        self._prefix = prefix
        root = self._root(prefix)
        if not self.config.optimise:
            return self._first_plans(root, started)
        return self._branch_and_bound(root, started)

    def _branch_and_bound(self, root: _Node, started: float) -> PlanningResult:
        """Depth-first branch and bound keeping the ``k_best`` cheapest distinct plans."""
        config = self.config
        stats = self._stats
        k = config.k_best
        deadline = None if config.time_limit_s is None else started + config.time_limit_s
        max_nodes = config.max_nodes
        incumbents: list[tuple[float, int, Plan]] = []
        seen_signatures: set[tuple[Any, ...]] = set()
        bound = _INFINITY  # total cost of the k-th best plan so far
        stack = [root]
        iterations = 0
        while stack:
            node = stack.pop()
            if self._prunable(node, bound):
                stats.nodes_pruned += 1
                continue
            if not node.agenda:
                plan = self._complete(node)
                stats.plans_found += 1
                signature = plan.signature()
                if signature in seen_signatures:
                    continue
                seen_signatures.add(signature)
                incumbents.append((plan.cost.total, stats.plans_found, plan))
                incumbents.sort(key=lambda item: (item[0], item[1]))
                del incumbents[k:]
                if len(incumbents) >= k:
                    bound = incumbents[-1][0]
                continue
            if max_nodes is not None and stats.nodes_expanded >= max_nodes:
                stats.limit_reached = "nodes"
                break
            iterations += 1
            if deadline is not None and (iterations & 63) == 0 and time.perf_counter() > deadline:
                stats.limit_reached = "time"
                break
            if node.expanded is not None:
                children, node.expanded = node.expanded, None
            else:
                stats.nodes_expanded += 1
                children = self._expand(node)
                stats.nodes_generated += len(children)
            scored = []
            for order, child in enumerate(children):
                child = self._advance(child, bound)
                if child is None:
                    continue
                if self._prunable(child, bound):
                    stats.nodes_pruned += 1
                    continue
                scored.append((child.bound(), order, child))
            scored.sort(key=lambda item: (item[0], item[1]))
            stack.extend(child for _, _, child in reversed(scored))
        else:
            stats.exhausted = True
        if not incumbents and stats.limit_reached is not None:
            # The bound stopped the search before any plan: fall back to the first plan in
            # declaration order (cheap, like GTPyhop), so a bounded search still answers.
            stats.fallback_first_plan = True
            extra = max(max_nodes or 0, _FALLBACK_NODES)
            return self._first_plans(root, started, stats.nodes_expanded + extra)
        stats.seconds = time.perf_counter() - started
        if not incumbents:
            raise self._no_plan_error()
        plans = [plan for _, _, plan in incumbents]
        for rank, plan in enumerate(plans, start=1):
            plan.rank = rank
        return PlanningResult(plans=plans, stats=stats, optimal=stats.exhausted, rules=self.rules)

    def _first_plans(self, root: _Node, started: float, max_nodes: int | None = -1) -> PlanningResult:
        """Depth-first search in declaration order, children produced lazily; stops at the
        first ``k_best`` plans (no optimisation), as GTPyhop's search does.

        ``max_nodes`` overrides the configured node bound (``-1``: use it); the time bound
        applies only to a search of its own, not to a fallback.
        """
        config = self.config
        stats = self._stats
        fallback = max_nodes != -1
        max_nodes = config.max_nodes if max_nodes == -1 else max_nodes
        deadline = None if (config.time_limit_s is None or fallback) else started + config.time_limit_s
        plans: list[Plan] = []
        seen: set[tuple[Any, ...]] = set()
        stack: list[Any] = [root]
        while stack:
            top = stack[-1]
            if isinstance(top, _Node):
                stack.pop()
                if not top.agenda:
                    plan = self._complete(top)
                    stats.plans_found += 1
                    if plan.signature() not in seen:
                        seen.add(plan.signature())
                        plans.append(plan)
                        if len(plans) >= config.k_best:
                            break
                    continue
                if max_nodes is not None and stats.nodes_expanded >= max_nodes:
                    stats.limit_reached = "nodes"
                    break
                if deadline is not None and (stats.nodes_expanded & 127) == 0 and time.perf_counter() > deadline:
                    stats.limit_reached = "time"
                    break
                stats.nodes_expanded += 1
                stack.append(self._iter_children(top))
                continue
            child = next(top, None)
            if child is None:
                stack.pop()
                continue
            stats.nodes_generated += 1
            stack.append(child)
        else:
            stats.exhausted = not fallback
        stats.seconds = time.perf_counter() - started
        if not plans:
            raise self._no_plan_error()
        for rank, plan in enumerate(plans, start=1):
            plan.rank = rank
        return PlanningResult(plans=plans, stats=stats, optimal=False, rules=self.rules)

    # -- root --------------------------------------------------------------------------------

    def _root(self, prefix: Prefix | None) -> _Node:
        name, args = self.problem.task  # type: ignore[misc]
        node = _Node()
        if prefix is None:
            node.dynamic = self.problem.initial_state().dynamic
            node.tracks = {agent: (0.0, 0, ()) for agent in self.schema.agents}
            node.times = {}
            node.penalties = tuple(0.0 for _ in self.monotone)
            node.social = 0.0
            node.g = 0.0
            node.n_actions = 0
            release = 0.0
        else:
            node.dynamic = dict(prefix.state.dynamic)
            node.tracks = dict(prefix.tracks)
            node.times = dict(prefix.times)
            node.penalties = prefix.penalties
            node.social = sum(w * p for w, p in zip(self.weights, prefix.penalties))
            node.g = prefix.cost
            node.n_actions = len(prefix.actions)
            release = prefix.release_time
        view = StateView(self.schema, node.dynamic)
        is_action = self.domain.is_action(name)
        top = _Pending(0, (0,), name, tuple(args), frozenset(), release, self._lower_bound(name, tuple(args), view), is_action)
        node.agenda = (top,)
        node.effort = self._effort[name]
        node.h = top.lb
        node.hd = self._dynamic_bound(node)
        node.ha = None
        node.trail = None
        node.next_id = 1
        node.depth = 0
        return node

    def _prepare_bounds(self) -> None:
        """For every task name: whether it is an action, and how to compute its lower bound
        (``None`` when it is always 0)."""
        self._is_action: dict[str, bool] = {name: True for name in self.domain.actions}
        self._bound_of: dict[str, tuple[tuple[str, ...], Any] | None] = {}
        enabled = self.config.lower_bounds
        for name, action in self.domain.actions.items():
            source = action.source
            zero = source.min_cost in (None, 0, 0.0) and not (isinstance(source.cost, (int, float)) and source.cost)
            covered = name in self._agenda_covers  # counted once by the agenda bound instead
            self._bound_of[name] = None if zero or covered or not enabled else (action.params, action.min_cost)
        for name, task in self.domain.tasks.items():
            self._is_action[name] = False
            zero = task.source.lower_bound in (None, 0, 0.0) or name in self.dynamic_tasks
            self._bound_of[name] = None if zero or not enabled else (task.params, task.lower_bound)

    def _prepare_goals(self) -> dict[str, list[list[Any]]]:
        """Per compound task, its methods' distinct goals (methods often share one)."""
        goals: dict[str, list[list[Any]]] = {}
        for name, task in self.domain.tasks.items():
            seen: set[tuple[str, ...]] = set()
            goals[name] = []
            for method in task.methods:
                if not method.goal:
                    continue
                key = tuple(condition.describe({}) for condition in method.goal)
                if key not in seen:
                    seen.add(key)
                    goals[name].append(method.goal)
        return goals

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
                return _INFINITY
            visiting.add(name)
            best = 0.0
            for method in self.domain.tasks[name].methods:
                total = 0.0
                for template in method.subtasks:
                    repeat = 1.0
                    if template.foreach is not None:
                        over = template.foreach[1]
                        member_type = over if isinstance(over, str) else over.value_type
                        repeat = float(len(self.schema.by_type[member_type])) if member_type in self.schema.by_type else _INFINITY
                    total += repeat * effort(template.task)
                best = max(best, total)
            visiting.discard(name)
            efforts[name] = best
            return best

        for name in list(self.domain.actions) + list(self.domain.tasks):
            effort(name)
        return efforts

    def _effort_of(self, agenda: tuple[_Pending, ...]) -> float:
        return sum(self._effort[pending.name] for pending in agenda)

    def _prunable(self, node: _Node, bound: float) -> bool:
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
        if not self.partial_rules or bound == _INFINITY:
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

    def _agenda_value(self, node: _Node) -> float:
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

    def _dynamic_bound(self, node: _Node) -> float:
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

    def _advance(self, node: _Node, bound: float) -> _Node | None:
        """Follow forced moves (a single successor) from ``node`` so that its bound includes
        the costs they are sure to add, stopping at the first real choice (whose successors
        are kept on the node); returns ``None`` for a dead end."""
        stats = self._stats
        max_nodes = self.config.max_nodes
        while node.agenda:
            if self._prunable(node, bound):
                return node
            if max_nodes is not None and stats.nodes_expanded >= max_nodes:
                return node
            if self.config.interleaving != "leftmost":
                return node
            stats.nodes_expanded += 1
            successors = self._expand(node)
            stats.nodes_generated += len(successors)
            if not successors:
                return None
            if len(successors) > 1:
                node.expanded = successors  # a real choice: keep the work for when it is popped
                return node
            node = successors[0]
        return node

    # -- expansion ---------------------------------------------------------------------------

    def _expand(self, node: _Node) -> list[_Node]:
        if self.config.interleaving == "leftmost":
            candidates = (0,)
        else:
            candidates = tuple(i for i, pending in enumerate(node.agenda) if not pending.preds)
        children: list[_Node] = []
        for position in candidates:
            pending = node.agenda[position]
            if pending.preds:  # pragma: no cover - guarded by the canonical order
                raise AssertionError(f"internal error: leftmost task {pending.name} is not ready")
            if pending.is_action:
                child = self._apply_action(node, position, pending)
                if child is not None:
                    children.append(child)
            else:
                children.extend(self._decompose(node, position, pending))
        return children

    # -- actions -----------------------------------------------------------------------------

    def _apply_action(self, node: _Node, position: int, pending: _Pending) -> _Node | None:
        action = self.domain.actions[pending.name]
        binding = dict(zip(action.params, pending.args))
        reads: set[Key] = set()
        view = StateView(self.schema, node.dynamic, reads)
        for condition in action.preconditions:
            if not condition.holds(view, binding):
                self._record_action_failure(node, pending, action, binding, condition)
                return None
        if action.ia is not None and self.ia is not None:
            reason = self._ia_reason(action.ia, binding, view)
            if reason is not None:
                self._record_failure(node.depth, pending, False, [(action.name, binding, None, (reason,))], node.dynamic)
                return None
        cost = float(action.cost(view, binding))
        duration = float(action.duration(view, binding))
        if duration < 0 or math.isnan(duration):
            raise DomainError(f"action {format_call(pending.name, pending.args)} has duration {duration}; durations must be >= 0")
        dynamic = dict(node.dynamic)
        writes: set[Key] = set()
        writer = StateWriter(self.schema, dynamic, reads, writes)
        for effect in action.effects:
            effect.apply(writer, binding)
        agents = tuple(pending.args[i] for i in action.agent_indices)
        return self._append_action(node, position, pending, agents, cost, duration, reads, writes, dynamic)

    def _append_action(
        self,
        node: _Node,
        position: int,
        pending: _Pending,
        agents: tuple[str, ...],
        cost: float,
        duration: float,
        reads: set[Key],
        writes: set[Key],
        dynamic: dict[Key, Any],
    ) -> _Node:
        times = node.times
        tracks = node.tracks
        start = pending.not_before
        for agent in agents:
            agent_end = tracks[agent][0]
            if agent_end > start:
                start = agent_end
        producers: dict[int, list[Key]] = {}
        producer_agents: dict[int, tuple[str, ...]] = {}
        for key in reads:
            record = times.get(key)
            if record is not None:
                writer, writer_end = record[0], record[1]
                if writer_end > start:
                    start = writer_end
                if writer >= 0:
                    producers.setdefault(writer, []).append(key)
                    producer_agents[writer] = record[3]
        for key in writes:
            record = times.get(key)
            if record is not None:
                if record[2] > start:
                    start = record[2]
                if record[1] > start:
                    start = record[1]
        end = start + duration
        index = node.n_actions
        planned = PlannedAction(index, pending.name, pending.args, agents, start, end, cost, pending.id)
        if producers:
            agent_set = set(agents)
            fact_names = self._fact_names
            fact_name = self._fact_name
            links = tuple(
                CausalLink(
                    producer,
                    index,
                    tuple(sorted([fact_names[key] if key in fact_names else fact_name(key) for key in keys])),
                    agent_set.isdisjoint(producer_agents[producer]),
                )
                for producer, keys in sorted(producers.items())
            )
        else:
            links = ()
        new_times = dict(times)
        for key in reads:
            if key in writes:
                continue
            record = new_times.get(key)
            if record is None:
                new_times[key] = (-1, 0.0, end, ())
            elif end > record[2]:
                new_times[key] = (record[0], record[1], end, record[3])
        written = (index, end, end, agents)
        for key in writes:
            new_times[key] = written
        new_tracks = dict(tracks)
        gaps = {}
        previous = {}
        history = self.history
        for agent in agents:
            agent_end, count, recent = tracks[agent]
            gaps[agent] = (start - agent_end) if count else 0.0
            previous[agent] = recent
            new_tracks[agent] = (end, count + 1, (recent + (planned,))[-history:] if history else ())
        if self.monotone:
            context = StepContext(planned, previous, gaps, links)
            penalties = []
            social = node.social
            for p, rule in zip(node.penalties, self.monotone):
                context.penalty = p
                step = rule.step(context)
                penalties.append(p + step)
                social += rule.weight * step
            penalties = tuple(penalties)
        else:
            penalties = node.penalties
            social = node.social
        child = _Node()
        child.dynamic = dynamic
        child.tracks = new_tracks
        child.times = new_times
        child.g = node.g + cost
        child.penalties = penalties
        child.social = social
        child.h = node.h - pending.lb
        child.n_actions = index + 1
        child.next_id = node.next_id
        child.depth = node.depth + 1
        child.trail = ((planned, links), node.trail)
        child.agenda = self._finish_in_agenda(node.agenda, position, pending.id, end, ())
        child.effort = node.effort - len(agents)
        if writes.isdisjoint(node.hd_reads) and pending.name not in self.dynamic_tasks:
            child.hd, child.hd_reads = node.hd, node.hd_reads
        else:
            child.hd = self._dynamic_bound(child)
        child.ha = None
        return child

    def _fact_name(self, key: Key) -> str:
        """``"entity.attribute"`` for a fact key (cached: links name their facts)."""
        name = self._fact_names[key] = f"{key[0]}.{key[1]}"
        return name

    @staticmethod
    def _finish_in_agenda(
        agenda: tuple[_Pending, ...], position: int, task_id: int, finish: float, replacement: tuple[int, ...]
    ) -> tuple[_Pending, ...]:
        """Remove a processed task; successors wait for ``replacement`` (its children) instead,
        or, when it has none, only for ``finish``."""
        if not any(task_id in pending.preds for pending in agenda):
            return agenda[:position] + agenda[position + 1:]
        result = []
        for index, pending in enumerate(agenda):
            if index == position:
                continue
            if task_id in pending.preds:
                preds = pending.preds - {task_id}
                if replacement:
                    preds = preds | frozenset(replacement)
                    pending = pending.replace(preds, pending.not_before)
                else:
                    pending = pending.replace(preds, max(pending.not_before, finish))
            result.append(pending)
        return tuple(result)

    # -- methods -----------------------------------------------------------------------------

    def _decompose(self, node: _Node, position: int, pending: _Pending) -> list[_Node]:
        return list(self._iter_decompose(node, position, pending))

    def _iter_decompose(self, node: _Node, position: int, pending: _Pending):
        """Yield the children of decomposing ``pending``, one per method and binding, lazily."""
        task = self.domain.tasks[pending.name]
        binding = dict(zip(task.params, pending.args))
        view = StateView(self.schema, node.dynamic)
        for goal in self._goals[pending.name]:
            if all(condition.holds(view, binding) for condition in goal):
                yield self._achieved(node, position, pending)
                return
        produced = False
        attempts: list[tuple[Any, ...]] | None = [] if node.depth >= self._failure_depth else None
        for method in task.methods:
            for full in self._bindings(node, task, method, binding, view, attempts):
                produced = True
                yield self._instantiate(node, position, pending, method, full, view)
        if not produced and attempts is not None:
            self._record_failure(node.depth, pending, True, attempts, node.dynamic)

    def _iter_children(self, node: _Node):
        """Children of ``node`` produced one at a time (first-plan search)."""
        if self.config.interleaving == "leftmost":
            pending = node.agenda[0]
            if pending.is_action:
                child = self._apply_action(node, 0, pending)
                if child is not None:
                    yield child
            else:
                yield from self._iter_decompose(node, 0, pending)
        else:
            yield from self._expand(node)

    def _achieved(self, node: _Node, position: int, pending: _Pending) -> _Node:
        child = self._copy_node(node)
        child.h = node.h - pending.lb
        child.agenda = self._finish_in_agenda(node.agenda, position, pending.id, pending.not_before, ())
        child.effort = self._effort_of(child.agenda) if node.effort == _INFINITY else node.effort - self._effort[pending.name]
        if pending.name in self.dynamic_tasks:
            child.hd = self._dynamic_bound(child)
        else:
            child.hd, child.hd_reads = node.hd, node.hd_reads
        child.ha = None
        child.trail = (_Decomposition(pending.id, None, (), (), ()), node.trail)
        return child

    def _copy_node(self, node: _Node) -> _Node:
        child = _Node()
        child.dynamic = node.dynamic
        child.tracks = node.tracks
        child.times = node.times
        child.g = node.g
        child.penalties = node.penalties
        child.social = node.social
        child.n_actions = node.n_actions
        child.next_id = node.next_id
        child.depth = node.depth + 1
        return child

    def _bindings(
        self,
        node: _Node,
        task: CompiledTask,
        method: CompiledMethod,
        binding: dict[str, Any],
        view: StateView,
        attempts: list[tuple[Any, ...]] | None,
    ):
        """Yield every binding of the method's variables that passes its preconditions and the
        IA table, in declaration order, skipping bindings symmetric to an earlier one."""
        failed = self._failed_conditions(method.stage_conditions[0], view, binding)
        if failed:
            if attempts is not None:
                attempts.append((method.name, dict(binding), failed, ()))
            return
        reasons = self._ia_reasons(method.stage_ia[0], binding, view)
        if reasons:
            if attempts is not None:
                attempts.append((method.name, dict(binding), None, tuple(reasons)))
            return
        if not method.variables:
            yield dict(binding)
            return
        yield from self._bind_from(node, task, method, dict(binding), view, 0, attempts)

    def _bind_from(
        self,
        node: _Node,
        task: CompiledTask,
        method: CompiledMethod,
        binding: dict[str, Any],
        view: StateView,
        index: int,
        attempts: list[tuple[Any, ...]] | None,
    ):
        name, domain_spec = method.variables[index]
        candidates = self._candidates(domain_spec, view, binding)
        last = index == len(method.variables) - 1
        conditions = method.stage_conditions[index + 1]
        ia_uses = method.stage_ia[index + 1]
        symmetry = self.symmetry
        units = symmetry.unit_of if symmetry is not None else {}
        for candidate in candidates:
            if candidate in units:
                binding.pop(name, None)
                if symmetry.is_redundant(node, candidate, candidates, binding):
                    self._stats.symmetric_skipped += 1
                    continue
            binding[name] = candidate
            reasons = self._ia_reasons(ia_uses, binding, view)
            if reasons:
                if attempts is not None:
                    attempts.append((method.name, dict(binding), None, tuple(reasons)))
                continue
            failed = self._failed_conditions(conditions, view, binding)
            if failed:
                if attempts is not None:
                    attempts.append((method.name, dict(binding), failed, ()))
                continue
            if last:
                yield dict(binding)
            else:
                yield from self._bind_from(node, task, method, binding, view, index + 1, attempts)
        binding.pop(name, None)

    def _candidates(self, domain_spec: str | CompiledTerm, view: StateView, binding: dict[str, Any]) -> tuple[Any, ...]:
        if isinstance(domain_spec, str):
            return self.schema.by_type[domain_spec]
        collection = domain_spec.evaluate(view, binding)
        return self._ordered_members(collection, domain_spec.value_type)

    def _ordered_members(self, collection: Any, member_type: str) -> tuple[Any, ...]:
        if member_type in self.schema.by_type:
            return tuple(entity for entity in self.schema.by_type[member_type] if entity in collection)
        return tuple(sorted(collection, key=lambda value: (str(type(value)), str(value))))

    @staticmethod
    def _failed_conditions(conditions, view: StateView, binding: dict[str, Any]):
        for condition in conditions:
            if not condition.holds(view, binding):
                return condition
        return None

    def _ia_reasons(self, uses, binding: dict[str, Any], view: StateView) -> list[str]:
        if self.ia is None or not uses:
            return []
        reasons = []
        for use in uses:
            reason = self._ia_reason(use, binding, view)
            if reason is not None:
                reasons.append(reason)
        return reasons

    def _ia_reason(self, use, binding: dict[str, Any], view: StateView) -> str | None:
        performer = use.performer.evaluate(view, binding)
        supporters = tuple(supporter.evaluate(view, binding) for supporter in use.supporters)
        cache = self._ia_cache
        key = (use.subtask, performer, supporters)
        if cache is not None and key in cache:
            return cache[key]
        reason = self.ia.may_perform(use.subtask, performer, view, supported=bool(supporters))
        if reason is None:
            for supporter in supporters:
                reason = self.ia.may_support(use.subtask, supporter, view)
                if reason is not None:
                    break
        if cache is not None:
            cache[key] = reason
        return reason

    def _instantiate(
        self,
        node: _Node,
        position: int,
        pending: _Pending,
        method: CompiledMethod,
        binding: dict[str, Any],
        view: StateView,
    ) -> _Node:
        instances: list[tuple[str, tuple[Any, ...], list[int]]] = []
        resolved: dict[int, list[int]] = {}
        ordering: list[tuple[int, int]] = []
        next_id = node.next_id
        for template in method.subtasks:
            preds: list[int] = []
            for pred in template.after:
                preds.extend(resolved[pred])
            if template.foreach is None:
                args = tuple(term.evaluate(view, binding) for term in template.args)
                instances.append((template.task, args, preds))
                resolved[template.id] = [next_id + len(instances) - 1]
                continue
            var, over, where, sequential = template.foreach
            if isinstance(over, str):
                members = self.schema.by_type[over]
            else:
                members = self._ordered_members(over.evaluate(view, binding), over.value_type)
            made: list[int] = []
            inner = dict(binding)
            for member in members:
                inner[var] = member
                if any(not condition.holds(view, inner) for condition in where):
                    continue
                args = tuple(term.evaluate(view, inner) for term in template.args)
                member_preds = list(preds)
                if sequential and made:
                    member_preds.append(made[-1])
                instances.append((template.task, args, member_preds))
                made.append(next_id + len(instances) - 1)
            resolved[template.id] = (made[-1:] if sequential else made) if made else list(preds)
        new_pending = []
        children_ids = []
        lb_total = 0.0
        for offset, (name, args, preds) in enumerate(instances):
            task_id = next_id + offset
            children_ids.append(task_id)
            lb = self._lower_bound(name, args, view)
            lb_total += lb
            for pred in preds:
                ordering.append((pred, task_id))
            new_pending.append(
                _Pending(task_id, pending.key + (offset,), name, args, frozenset(preds), pending.not_before, lb,
                         self._is_action[name])
            )
        child = self._copy_node(node)
        child.next_id = next_id + len(instances)
        child.h = node.h - pending.lb + lb_total
        rest = self._finish_in_agenda(node.agenda, position, pending.id, pending.not_before, tuple(children_ids))
        child.agenda = rest[:position] + tuple(new_pending) + rest[position:]
        if node.effort == _INFINITY:
            child.effort = self._effort_of(child.agenda)
        else:
            effort = self._effort
            child.effort = node.effort - effort[pending.name] + sum(effort[name] for name, _, _ in instances)
        if pending.name in self.dynamic_tasks or any(name in self.dynamic_tasks for name, _, _ in instances):
            child.hd = self._dynamic_bound(child)
        else:
            child.hd, child.hd_reads = node.hd, node.hd_reads
        child.ha = None
        names = tuple((name, args) for name, args, _ in instances)
        chosen = tuple((name, binding[name]) for name, _ in method.variables)
        child.trail = (_Decomposition(pending.id, (method.name, chosen), tuple(children_ids), tuple(ordering), names), node.trail)
        return child

    # -- completion --------------------------------------------------------------------------

    def _complete(self, node: _Node) -> Plan:
        actions: list[PlannedAction] = []
        links: list[CausalLink] = []
        decompositions: list[_Decomposition] = []
        trail = node.trail
        while trail is not None:
            record, trail = trail
            if isinstance(record, _Decomposition):
                decompositions.append(record)
            else:
                planned, action_links = record
                actions.append(planned)
                links.extend(action_links)
        actions.reverse()
        decompositions.reverse()
        if self._prefix is not None:
            actions = list(self._prefix.actions) + actions
            links = list(self._prefix.links) + links
        links.sort(key=lambda link: (link.consumer, link.producer))
        tree = self._build_tree(actions, decompositions)
        plan = Plan(actions=actions, links=links, tree=tree, root=0, agents=self.schema.agents)
        fill_tree_agents(plan)
        score_plan(plan, self.rules)
        for rule, accumulated in zip(self.monotone, node.penalties):
            final = plan.cost.rules[rule.name].raw
            if abs(final - accumulated) > 1e-6 * max(1.0, abs(final)):
                raise DomainError(
                    f"social rule {rule.name!r} is declared monotone but its step() increments add up to "
                    f"{accumulated:g} while final() gives {final:g} for the same plan; make step() return "
                    f"the penalty each appended action adds, or declare the rule monotone = False"
                )
        return plan

    def _build_tree(self, actions: list[PlannedAction], decompositions: list[_Decomposition]) -> dict[int, TreeNode]:
        name, args = self.problem.task  # type: ignore[misc]
        tree = {0: TreeNode(0, name, tuple(args), "action" if self.domain.is_action(name) else "method")}
        for record in decompositions:
            node = tree[record.task_id]
            if record.method is None:
                node.kind = "achieved"
                continue
            method_name, chosen = record.method
            node.method = method_name if not chosen else (
                method_name + "[" + ", ".join(f"?{name}={value}" for name, value in chosen) + "]"
            )
            node.children = list(record.children)
            node.ordering = sorted(set(record.ordering))
            for child_id, (child_name, child_args) in zip(record.children, record.names):
                tree[child_id] = TreeNode(
                    child_id, child_name, child_args,
                    "action" if self.domain.is_action(child_name) else "method",
                    parent=record.task_id,
                )
        for action in actions:
            if action.task_id >= 0 and not action.executed and action.task_id in tree:
                tree[action.task_id].action = action.index
        return tree

    # -- failures ----------------------------------------------------------------------------

    def _record_action_failure(self, node: _Node, pending: _Pending, action: CompiledAction, binding, condition) -> None:
        self._record_failure(node.depth, pending, False, [(action.name, binding, condition, ())], node.dynamic)

    def _record_failure(self, depth: int, pending: _Pending, compound: bool, attempts, dynamic) -> None:
        if depth < self._failure_depth:
            return
        if depth > self._failure_depth:
            self._failure_depth = depth
            self._failure_records = []
        if len(self._failure_records) < 4:
            self._failure_records.append((pending, compound, list(attempts[:64]), dynamic))

    def _no_plan_error(self) -> NoPlanFoundError:
        stats = self._stats
        failure = None
        if self._failure_records:
            pending, compound, attempts, dynamic = self._failure_records[0]
            view = StateView(self.schema, dynamic)
            failure = SearchFailure(
                depth=self._failure_depth,
                task=format_call(pending.name, pending.args),
                compound=compound,
                attempts=[self._describe_attempt(attempt, view) for attempt in attempts],
            )
        limit = stats.limit_reached is not None
        name, args = self.problem.task  # type: ignore[misc]
        lines = [f"no plan found for {format_call(name, args)} in problem {self.problem.name!r}"]
        if limit:
            lines.append(
                f"the search stopped at its {stats.limit_reached} limit after {stats.nodes_expanded} expansions; "
                "raise SearchConfig.max_nodes / time_limit_s"
            )
        if failure is not None:
            lines.append(failure.explain())
            if failure.compound and not failure.attempts:
                lines.append("  (no method of this task has a binding: its variables have no candidates)")
        message = "\n".join(lines)
        if failure is not None and failure.compound:
            return NoApplicableDecompositionError(message, failure, limit)
        return NoPlanFoundError(message, failure, limit)

    @staticmethod
    def _describe_attempt(attempt: tuple[Any, ...], view: StateView) -> FailedAttempt:
        name, binding, condition, reasons = attempt
        shown = ", ".join(f"?{k}={v}" for k, v in binding.items())
        unmet: list[str] = []
        if condition is not None:
            try:
                unmet.append(condition.explain(view, binding))
            except Exception as error:  # noqa: BLE001 - wording a failure
                unmet.append(f"{condition.describe(binding)} (raised {error})")
        unmet.extend(reasons)
        return FailedAttempt(f"{name}({shown})", tuple(unmet))


# --------------------------------------------------------------------------------------------
# Symmetry
# --------------------------------------------------------------------------------------------


class _Symmetry:
    """Swaps of declared interchangeable units, checked against search nodes."""

    def __init__(self, problem: Problem, schema: StateSchema) -> None:
        self.schema = schema
        self.unit_of: dict[str, list[tuple[int, int]]] = {}
        self.groups = problem.interchangeable
        self.swaps: dict[tuple[int, int, int], dict[str, str]] = {}
        for group_index, units in enumerate(self.groups):
            for unit_index, unit in enumerate(units):
                for entity in unit:
                    self.unit_of.setdefault(entity, []).append((group_index, unit_index))
            for i in range(len(units)):
                for j in range(i + 1, len(units)):
                    mapping = {}
                    for a, b in zip(units[i], units[j]):
                        mapping[a] = b
                        mapping[b] = a
                    if self._static_symmetric(mapping):
                        self.swaps[(group_index, i, j)] = mapping
        self.entity_keys: dict[str, tuple[str, ...]] = {
            entity: tuple(
                attribute for attribute, spec in schema.domain.types[type_name].attributes.items() if not spec.static
            )
            for entity, type_name in schema.entity_types.items()
        }
        unit_types = {schema.entity_types[e] for units in self.groups for unit in units for e in unit}
        # Dynamic facts whose value may name a swapped entity (they must be fixed by a swap).
        self.reference_keys: tuple[Key, ...] = tuple(
            (entity, attribute)
            for entity, type_name in schema.entity_types.items()
            for attribute, spec in schema.domain.types[type_name].attributes.items()
            if not spec.static and (spec.value_type in unit_types or spec.value_type == "any")
        )

    @staticmethod
    def _map(value: Any, mapping: dict[str, str]) -> Any:
        """Apply a swap to a value (entity names inside sets and tuples too)."""
        if isinstance(value, str):
            return mapping.get(value, value)
        if isinstance(value, frozenset):
            return frozenset(_Symmetry._map(v, mapping) for v in value)
        if isinstance(value, tuple):
            return tuple(_Symmetry._map(v, mapping) for v in value)
        return value

    def _static_symmetric(self, mapping: dict[str, str]) -> bool:
        static = self.schema.static
        for (entity, attribute), value in static.items():
            image = (mapping.get(entity, entity), attribute)
            if static.get(image, _MISSING) != self._map(value, mapping):
                return False
        return True

    def is_redundant(self, node: _Node, candidate: Any, candidates: tuple[Any, ...], binding: dict[str, Any]) -> bool:
        """Whether ``candidate`` can be skipped: an earlier candidate is its image under a swap
        that maps the node (and every value bound so far) onto itself."""
        units = self.unit_of.get(candidate) if isinstance(candidate, str) else None
        if not units:
            return False
        position = candidates.index(candidate)
        for group_index, unit_index in units:
            for other in range(unit_index):
                mapping = self.swaps.get((group_index, other, unit_index))
                if mapping is None:
                    continue
                image = mapping[candidate]
                if image == candidate or image not in candidates or candidates.index(image) > position:
                    continue
                if any(self._map(value, mapping) != value for value in binding.values()):
                    continue
                if self._node_symmetric(node, (group_index, other, unit_index), mapping):
                    return True
        return False

    def _node_symmetric(self, node: _Node, swap: tuple[int, int, int], mapping: dict[str, str]) -> bool:
        if node.cache is None:
            node.cache = {}
        cached = node.cache.get(swap)
        if cached is not None:
            return cached
        result = self._check(node, mapping)
        node.cache[swap] = result
        return result

    def _check(self, node: _Node, mapping: dict[str, str]) -> bool:
        for pending in node.agenda:
            for arg in pending.args:
                if arg in mapping:
                    return False
        tracks = node.tracks
        acted = False
        for agent in mapping:
            if agent in tracks:
                a, b = tracks[agent], tracks[mapping[agent]]
                if a[0] != b[0] or a[1] != b[1] or tuple(x.name for x in a[2]) != tuple(x.name for x in b[2]):
                    return False
                acted = acted or a[1] > 0
        dynamic = node.dynamic
        times = node.times
        map_value = self._map
        for entity, image in mapping.items():
            for attribute in self.entity_keys.get(entity, ()):
                if dynamic.get((image, attribute), _MISSING) != map_value(dynamic.get((entity, attribute), _MISSING), mapping):
                    return False
                ta, tb = times.get((entity, attribute)), times.get((image, attribute))
                if (ta is None) != (tb is None):
                    return False
                if ta is not None and (ta[1] != tb[1] or ta[2] != tb[2] or map_value(ta[3], mapping) != tb[3]):
                    return False
        for key in self.reference_keys:
            if key[0] not in mapping and map_value(dynamic.get(key, _MISSING), mapping) != dynamic.get(key, _MISSING):
                return False
        if acted:
            # Facts of other entities last written by a swapped agent would link differently.
            for (entity, attribute), record in times.items():
                if entity not in mapping and map_value(record[3], mapping) != record[3]:
                    return False
        return True


_MISSING = object()


def plan(problem: Problem, config: SearchConfig | None = None) -> PlanningResult:
    """Plan a problem (shorthand for ``Planner(problem, config).plan()``).

    Args:
        problem: The problem.
        config: Search configuration (default :class:`SearchConfig`).

    Returns:
        The planning result.

    Raises:
        NoPlanFoundError: When no plan is found.
    """
    return Planner(problem, config).plan()


def initial_world(problem: Problem, changes: Sequence[StateChange] = ()) -> WorldState:
    """The problem's initial state with optional changes applied.

    Args:
        problem: The problem.
        changes: Changes to apply.

    Returns:
        The state.
    """
    return problem.initial_state().with_changes(changes)
