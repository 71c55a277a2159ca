"""Failure explanation: the deepest failures a search met, worded into the error raised when
it finds no plan."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from planner.errors import FailedAttempt, NoApplicableDecompositionError, NoPlanFoundError, SearchFailure
from planner.plan import format_call
from planner.problem import Key, Problem, StateSchema, StateView
from planner.search.nodes import Pending

if TYPE_CHECKING:
    from planner.search import SearchStats

#: Failures kept at the deepest failing depth, and attempts kept per failure.
_KEPT_FAILURES = 4
_KEPT_ATTEMPTS = 64

# One failed attempt, as a tuple ``(name, binding, condition, reasons)``: the method or action,
# the binding tried, the first condition that did not hold (or ``None``), the IA reasons.
Attempt = tuple[str, dict[str, Any], Any, tuple[str, ...]]


class FailureLog:
    """The failures met at the deepest search depth so far."""

    def __init__(self) -> None:
        self.depth = -1
        self.records: list[tuple[Pending, bool, list[Attempt], dict[Key, Any]]] = []

    def record(
        self, depth: int, pending: Pending, compound: bool, attempts: Sequence[Attempt], dynamic: dict[Key, Any]
    ) -> None:
        """Note that a task had no applicable decomposition (or its action could not run).

        Args:
            depth: Search depth of the node.
            pending: The failing task.
            compound: Whether it is a compound task (else an action).
            attempts: The options tried and why each failed.
            dynamic: The node's dynamic facts (to word the failed conditions).
        """
        if depth < self.depth:
            return
        if depth > self.depth:
            self.depth = depth
            self.records = []
        if len(self.records) < _KEPT_FAILURES:
            self.records.append((pending, compound, list(attempts[:_KEPT_ATTEMPTS]), dynamic))

    def no_plan_error(self, problem: Problem, schema: StateSchema, stats: SearchStats) -> NoPlanFoundError:
        """The error to raise when the search ends without a plan.

        Args:
            problem: The problem searched.
            schema: Its state schema.
            stats: What the search did (the bound that stopped it, if any).

        Returns:
            A :class:`NoApplicableDecompositionError` when the deepest failure is a compound
            task, else a :class:`NoPlanFoundError`, naming the deepest failure.
        """
        failure = None
        if self.records:
            pending, compound, attempts, dynamic = self.records[0]
            view = StateView(schema, dynamic)
            failure = SearchFailure(
                depth=self.depth,
                task=format_call(pending.name, pending.args),
                compound=compound,
                attempts=[_describe_attempt(attempt, view) for attempt in attempts],
            )
        limit = stats.limit_reached is not None
        name, args = problem.task  # type: ignore[misc]
        lines = [f"no plan found for {format_call(name, args)} in problem {problem.name!r}"]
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


def _describe_attempt(attempt: Attempt, view: StateView) -> FailedAttempt:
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
