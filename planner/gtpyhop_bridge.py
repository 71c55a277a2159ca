"""Solve a problem's decomposition with GTPyhop (``gtpyhop-core`` on PyPI), as a reference.

The translation is mechanical, so GTPyhop searches exactly our decomposition:

* Dynamic attributes become GTPyhop state variables (one dict per attribute name, entity to
  value); static facts stay outside the state (GTPyhop's "rigid relations"), so GTPyhop copies
  only what changes.
* Every action becomes a GTPyhop action that checks the same compiled preconditions (and IA
  ruling) and applies the same compiled effects.
* Every compound task gets a first method that returns ``[]`` when a goal of the task holds,
  then one method per (our method, binding of its variables), in our enumeration order; each
  checks the same staged preconditions and IA rulings and returns the subtasks in our
  topological order (ForEach expanded). GTPyhop's depth-first search then tries exactly the
  alternatives our planner tries with ``optimise=False``, without social rules, and returns the
  same first plan.

GTPyhop is imported lazily; :class:`GTPyhopUnavailable` explains how to install it.
"""

from __future__ import annotations

import contextlib
import io
import itertools
import sys
import time
from dataclasses import dataclass
from typing import Any

from planner.compiled import CompiledDomain, CompiledMethod, CompiledTerm
from planner.errors import PlannerError
from planner.problem import Problem, StateSchema


class GTPyhopUnavailable(PlannerError):
    """GTPyhop is not installed."""


@dataclass
class GTPyhopResult:
    """GTPyhop's answer.

    Attributes:
        plan: Action calls ``(name, *args)`` in order, or ``None`` when GTPyhop found none.
        seconds: Wall-clock planning time (``find_plan`` only, not the translation).
        nodes: Tasks processed: actions tried plus compound-task refinements.
        methods_declared: GTPyhop methods the translation declared.
    """

    plan: list[tuple[Any, ...]] | None
    seconds: float
    nodes: int
    methods_declared: int


def _import_gtpyhop():
    """Import GTPyhop with its start-up banner silenced (it prints to stdout)."""
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            import gtpyhop  # noqa: PLC0415 - optional dependency
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise GTPyhopUnavailable(
            "GTPyhop is not installed; install the reference planner with 'pip install gtpyhop-core'"
        ) from error
    return gtpyhop


class _View:
    """Our read/write view interface over a GTPyhop state."""

    __slots__ = ("schema", "state", "_static", "_memo")

    def __init__(self, schema: StateSchema, state: Any) -> None:
        self.schema = schema
        self.state = state
        self._static = schema.static
        self._memo = None

    @property
    def memo(self) -> dict[Any, Any]:
        if self._memo is None:
            self._memo = {}
        return self._memo

    @property
    def ia_table(self):
        return self.schema.ia_table

    def get(self, entity: str, attribute: str) -> Any:
        values = self.state.__dict__.get(attribute)
        if values is not None and entity in values:
            return values[entity]
        try:
            return self._static[(entity, attribute)]
        except (KeyError, TypeError):
            raise self.schema.lookup_error(entity, attribute) from None

    def has(self, entity: str, attribute: str, item: Any) -> bool:
        return item in self.get(entity, attribute)

    def entities(self, type_name: str) -> tuple[str, ...]:
        return self.schema.by_type[type_name]

    def set(self, entity: str, attribute: str, value: Any) -> None:
        self.state.__dict__[attribute][entity] = value

    def insert(self, entity: str, attribute: str, item: Any) -> None:
        self.set(entity, attribute, self.get(entity, attribute) | {item})

    def remove(self, entity: str, attribute: str, item: Any) -> None:
        self.set(entity, attribute, self.get(entity, attribute) - {item})


class _Translation:
    """Declares a problem's domain in GTPyhop and counts the work GTPyhop does."""

    def __init__(self, problem: Problem) -> None:
        self.gtpyhop = _import_gtpyhop()
        self.problem = problem
        self.domain: CompiledDomain = problem.domain.compile()
        self.schema = problem.schema()
        self.ia = problem.ia_table
        self.nodes = 0
        self.methods_declared = 0
        self.gt_domain = self.gtpyhop.Domain(f"planner_{problem.domain.name}_{id(self)}")
        self._declare_actions()
        self._declare_methods()

    # -- state -----------------------------------------------------------------------------

    def initial_state(self) -> Any:
        """The problem's initial state as a GTPyhop state."""
        variables: dict[str, dict[str, Any]] = {}
        for (entity, attribute), value in self.problem.initial_state().dynamic.items():
            variables.setdefault(attribute, {})[entity] = value
        return self.gtpyhop.State("initial", **variables)

    def view(self, state: Any) -> _View:
        return _View(self.schema, state)

    # -- IA --------------------------------------------------------------------------------

    def _ia_allows(self, uses, view: _View, binding: dict[str, Any]) -> bool:
        if self.ia is None:
            return True
        for use in uses:
            performer = use.performer.evaluate(view, binding)
            if self.ia.may_perform(use.subtask, performer, view, supported=bool(use.supporters)) is not None:
                return False
            for supporter in use.supporters:
                if self.ia.may_support(use.subtask, supporter.evaluate(view, binding), view) is not None:
                    return False
        return True

    # -- actions ---------------------------------------------------------------------------

    def _declare_actions(self) -> None:
        functions = []
        for action in self.domain.actions.values():
            functions.append(self._action_function(action))
        self.gtpyhop.declare_actions(*functions)

    def _action_function(self, action):
        translation = self
        params = action.params
        preconditions = action.preconditions
        effects = action.effects
        ia_uses = [action.ia] if action.ia is not None else []

        def gt_action(state, *args):
            translation.nodes += 1
            view = _View(translation.schema, state)
            binding = dict(zip(params, args))
            for condition in preconditions:
                if not condition.holds(view, binding):
                    return False
            if ia_uses and not translation._ia_allows(ia_uses, view, binding):
                return False
            for effect in effects:
                effect.apply(view, binding)
            return state

        gt_action.__name__ = action.name
        return gt_action

    # -- methods ---------------------------------------------------------------------------

    def _declare_methods(self) -> None:
        for task in self.domain.tasks.values():
            methods = [self._goal_method(task)]
            for method in task.methods:
                for values in self._static_bindings(method):
                    methods.append(self._method_function(task, method, values))
            self.methods_declared += len(methods)
            self.gtpyhop.declare_task_methods(task.name, *methods)

    def _static_bindings(self, method: CompiledMethod):
        """Every combination of candidate values for the method's variables, in our order.

        Typed variables range over their type; ``Among`` variables over the entities of their
        member type (membership is checked when the method runs).
        """
        domains = []
        for name, spec in method.variables:
            if isinstance(spec, str):
                domains.append(self.schema.by_type[spec])
            else:
                member_type = spec.value_type
                if member_type not in self.schema.by_type:
                    raise PlannerError(
                        f"method {method.name}: variable ?{name} is chosen among values of type "
                        f"{member_type!r}; the GTPyhop translation needs an entity type"
                    )
                domains.append(self.schema.by_type[member_type])
        return itertools.product(*domains) if domains else [()]

    def _goal_method(self, task):
        translation = self
        params = task.params
        goals = [method.goal for method in task.methods if method.goal]

        def achieved(state, *args):
            translation.nodes += 1
            view = _View(translation.schema, state)
            binding = dict(zip(params, args))
            if any(all(condition.holds(view, binding) for condition in goal) for goal in goals):
                return []
            return False

        achieved.__name__ = f"{task.name}__achieved"
        return achieved

    def _method_function(self, task, method: CompiledMethod, values: tuple[Any, ...]):
        translation = self
        params = task.params
        goals = [m.goal for m in task.methods if m.goal]
        variables = method.variables
        stage_conditions = method.stage_conditions
        stage_ia = method.stage_ia

        def refine(state, *args):
            view = _View(translation.schema, state)
            binding = dict(zip(params, args))
            if any(all(condition.holds(view, binding) for condition in goal) for goal in goals):
                return False
            for stage in range(len(variables) + 1):
                if stage > 0:
                    name, spec = variables[stage - 1]
                    value = values[stage - 1]
                    if isinstance(spec, CompiledTerm) and value not in spec.evaluate(view, binding):
                        return False
                    binding[name] = value
                if not translation._ia_allows(stage_ia[stage], view, binding):
                    return False
                for condition in stage_conditions[stage]:
                    if not condition.holds(view, binding):
                        return False
            return translation._subtasks(method, view, binding)

        refine.__name__ = f"{method.name}__{'_'.join(map(str, values))}" if values else method.name
        return refine

    def _subtasks(self, method: CompiledMethod, view: _View, binding: dict[str, Any]) -> list[tuple[Any, ...]]:
        calls: list[tuple[Any, ...]] = []
        for template in method.subtasks:
            if template.foreach is None:
                calls.append((template.task, *(term.evaluate(view, binding) for term in template.args)))
                continue
            var, over, where, _ = template.foreach
            if isinstance(over, str):
                members = self.schema.by_type[over]
            else:
                collection = over.evaluate(view, binding)
                if over.value_type in self.schema.by_type:
                    members = tuple(e for e in self.schema.by_type[over.value_type] if e in collection)
                else:
                    members = tuple(sorted(collection, key=lambda value: (str(type(value)), str(value))))
            inner = dict(binding)
            for member in members:
                inner[var] = member
                if all(condition.holds(view, inner) for condition in where):
                    calls.append((template.task, *(term.evaluate(view, inner) for term in template.args)))
        return calls


def solve_with_gtpyhop(problem: Problem, recursion_limit: int = 100_000) -> GTPyhopResult:
    """Translate a problem to GTPyhop and find a plan with its recursive depth-first search.

    Args:
        problem: The problem (top task set).
        recursion_limit: Python recursion limit while GTPyhop runs (its search recurses once
            per task processed).

    Returns:
        The plan (or ``None``), the time ``find_plan`` took and the nodes it processed.

    Raises:
        GTPyhopUnavailable: When ``gtpyhop-core`` is not installed.
    """
    with contextlib.redirect_stdout(io.StringIO()):
        translation = _Translation(problem)
        gtpyhop = translation.gtpyhop
        gtpyhop.set_verbose_level(0)
        gtpyhop.set_recursive_planning(True)
    state = translation.initial_state()
    name, args = problem.task  # type: ignore[misc]
    previous_limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(previous_limit, recursion_limit))
    try:
        translation.nodes = 0
        started = time.perf_counter()
        plan = gtpyhop.find_plan(state, [(name, *args)])
        seconds = time.perf_counter() - started
    finally:
        sys.setrecursionlimit(previous_limit)
    return GTPyhopResult(
        plan=None if plan is False or plan is None else [tuple(step) for step in plan],
        seconds=seconds,
        nodes=translation.nodes,
        methods_declared=translation.methods_declared,
    )
