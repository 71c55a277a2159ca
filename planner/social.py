"""Social rules: weighted, pluggable penalties on a plan (HATP's social rules).

A rule scores a whole plan with :meth:`SocialRule.final`. A **monotone** rule's penalty can only
grow as actions are appended; it also implements :meth:`SocialRule.step`, the increase caused by
one appended action (the steps of a plan sum to its final penalty), which lets the search prune
partial plans with it. Non-monotone rules (effort balance) are scored on complete plans only.

Built-in rules (the paper's four):

* :class:`WastedTime` - time agents wait between consecutive actions of their stream.
* :class:`EffortBalance` - population standard deviation of the number of actions per agent.
* :class:`Intricacy` - causal links between actions of different agents' streams.
* :class:`UndesirableSequence` - occurrences of a user-given action sequence in one stream.

And one the paper's objective implies ("minimising the elapsed mission time"):

* :class:`Makespan` - the time the last action ends, so that a plan values parallel work (or
  the time the last action of given names ends: e.g. the last strike, when the mission's goal
  is reached).
"""

from __future__ import annotations

import abc

import heapq
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from planner.errors import DomainError

if TYPE_CHECKING:
    from planner.plan import CausalLink, Plan, PlannedAction


@dataclass(slots=True)
class StepContext:
    """What a monotone rule sees when one action is appended to a partial plan.

    Attributes:
        action: The appended action (with its start and end times).
        previous: For each of its agents, that agent's latest actions before it (oldest first,
            at most the longest ``history`` any rule asks for).
        gaps: For each of its agents, the time it waited since its previous action (0 for the
            agent's first action).
        new_links: Causal links ending at the appended action.
        penalty: The raw penalty so far of the rule being asked (set by the search before each
            rule's :meth:`SocialRule.step`): what a rule whose penalty is a running maximum
            needs.
    """

    action: "PlannedAction"
    previous: dict[str, tuple["PlannedAction", ...]]
    gaps: dict[str, float]
    new_links: tuple["CausalLink", ...]
    penalty: float = 0.0


class SocialRule(abc.ABC):
    """Base class of social rules.

    Attributes:
        name: Rule name, used in cost breakdowns.
        weight: Multiplies the raw penalty.
        monotone: Whether :meth:`step` is implemented and the penalty never decreases.
        permutation_invariant: Whether renaming interchangeable agents leaves the penalty
            unchanged (required for symmetry pruning).
        history: How many previous actions per agent :meth:`step` needs.
    """

    name = "rule"
    monotone = False
    permutation_invariant = True
    history = 0

    def __init__(self, weight: float) -> None:
        if weight < 0 or math.isnan(weight):
            raise DomainError(f"social rule {self.name!r} needs a weight >= 0, got {weight}")
        self.weight = float(weight)

    def step(self, context: StepContext) -> float:
        """Return the penalty increase caused by one appended action (monotone rules).

        Args:
            context: The appended action and its surroundings.

        Returns:
            The raw increase (>= 0).
        """
        return 0.0

    @abc.abstractmethod
    def final(self, plan: "Plan") -> float:
        """Return the raw penalty of a complete plan.

        Args:
            plan: The plan.

        Returns:
            The raw penalty (>= 0).
        """

    def partial_bound(self, counts: Sequence[int], remaining: float) -> float:
        """Lower bound on :meth:`final` for every completion of a partial plan (non-monotone
        rules may implement it to let the search prune; the default, 0, is always valid).

        Args:
            counts: Actions per agent so far, one entry per agent of the problem.
            remaining: Upper bound on the stream entries still to come (a joint action counts
                once per agent); may be ``math.inf``.

        Returns:
            A raw penalty no completion can go below.
        """
        return 0.0

    def describe(self) -> str:
        """One line saying what the rule penalises."""
        return self.__doc__.strip().splitlines()[0] if self.__doc__ else self.name


class WastedTime(SocialRule):
    """Time agents wait between consecutive actions of their stream."""

    name = "wasted_time"
    monotone = True

    def step(self, context: StepContext) -> float:
        return sum(context.gaps.values())

    def final(self, plan: "Plan") -> float:
        total = 0.0
        for stream in plan.streams().values():
            for before, after in zip(stream, stream[1:]):
                total += max(0.0, after.start - before.end)
        return total


class Makespan(SocialRule):
    """Time at which the plan's last action ends (the elapsed mission time).

    Args:
        weight: Penalty per time unit.
        names: Count only actions of these names (e.g. ``("strike",)``: the time the last
            strike ends); ``None`` counts every action.
        name: Rule name (default ``"makespan"``, or ``"makespan:" + names``).
    """

    monotone = True

    def __init__(self, weight: float, names: Sequence[str] | None = None, name: str | None = None) -> None:
        self.names = None if names is None else frozenset(names)
        if self.names is not None and not self.names:
            raise DomainError("Makespan names must be None (every action) or a non-empty set of action names")
        self.name = name or ("makespan" if self.names is None else "makespan:" + ",".join(sorted(self.names)))
        super().__init__(weight)

    def step(self, context: StepContext) -> float:
        if self.names is not None and context.action.name not in self.names:
            return 0.0
        return max(0.0, context.action.end - context.penalty)

    def final(self, plan: "Plan") -> float:
        if self.names is None:
            return plan.makespan
        return max((a.end for a in plan.actions if a.name in self.names), default=0.0)

    def describe(self) -> str:
        if self.names is None:
            return "time at which the plan's last action ends"
        return f"time at which the plan's last {', '.join(sorted(self.names))} ends"


class EffortBalance(SocialRule):
    """Imbalance of the number of actions per agent (population standard deviation)."""

    name = "effort_balance"
    monotone = False

    def final(self, plan: "Plan") -> float:
        counts = [len(stream) for stream in plan.streams().values()]
        if not counts:
            return 0.0
        mean = sum(counts) / len(counts)
        return math.sqrt(sum((count - mean) ** 2 for count in counts) / len(counts))

    def partial_bound(self, counts: Sequence[int], remaining: float) -> float:
        """Least standard deviation reachable by adding at most ``remaining`` actions anywhere.

        Adding an action to the least busy agent is the best single step; the minimum over the
        first ``0 .. remaining`` such steps is a lower bound (0 as soon as ``remaining`` could
        even every count out).
        """
        n = len(counts)
        if n == 0:
            return 0.0
        top = max(counts)
        gap = top * n - sum(counts)
        if remaining >= gap:
            return 0.0
        values = sorted(counts)
        total = float(sum(values))
        squares = float(sum(v * v for v in values))
        best = squares / n - (total / n) ** 2
        heap = list(values)
        for _ in range(int(remaining)):
            smallest = heapq.heappop(heap)
            heapq.heappush(heap, smallest + 1)
            total += 1.0
            squares += 2.0 * smallest + 1.0
            best = min(best, squares / n - (total / n) ** 2)
        return math.sqrt(max(best, 0.0))


class Intricacy(SocialRule):
    """Causal links between actions of different agents' streams."""

    name = "intricacy"
    monotone = True

    def step(self, context: StepContext) -> float:
        return float(sum(1 for link in context.new_links if link.crosses_agents))

    def final(self, plan: "Plan") -> float:
        return float(sum(1 for link in plan.links if link.crosses_agents))


Pattern = str | Callable[["PlannedAction"], bool]


class UndesirableSequence(SocialRule):
    """Occurrences of an undesired sequence of consecutive actions in one agent's stream.

    Args:
        pattern: Action names (or predicates on a planned action) that must not follow each
            other in one agent's stream, e.g. ``("land", "take_off")``.
        weight: Penalty per occurrence.
        name: Rule name (default ``"avoid:" + names``).
    """

    monotone = True

    def __init__(self, pattern: Sequence[Pattern], weight: float = 1.0, name: str | None = None) -> None:
        if not pattern:
            raise DomainError("UndesirableSequence needs a non-empty pattern")
        self.pattern = tuple(pattern)
        self.name = name or "avoid:" + ">".join(p if isinstance(p, str) else getattr(p, "__name__", "?") for p in self.pattern)
        self.history = len(self.pattern) - 1
        self.permutation_invariant = all(isinstance(p, str) for p in self.pattern)
        super().__init__(weight)

    @staticmethod
    def _matches(pattern: Pattern, action: "PlannedAction") -> bool:
        return action.name == pattern if isinstance(pattern, str) else bool(pattern(action))

    def _ends_here(self, window: Sequence["PlannedAction"]) -> bool:
        if len(window) < len(self.pattern):
            return False
        tail = window[-len(self.pattern):]
        return all(self._matches(p, a) for p, a in zip(self.pattern, tail))

    def step(self, context: StepContext) -> float:
        count = 0
        for agent in context.action.agents:
            window = context.previous.get(agent, ())[-self.history:] if self.history else ()
            if self._ends_here(tuple(window) + (context.action,)):
                count += 1
        return float(count)

    def final(self, plan: "Plan") -> float:
        count = 0
        for stream in plan.streams().values():
            for end in range(len(stream)):
                if self._ends_here(stream[: end + 1]):
                    count += 1
        return float(count)

    def describe(self) -> str:
        return "undesirable sequence " + " then ".join(
            p if isinstance(p, str) else getattr(p, "__name__", "predicate") for p in self.pattern
        )


@dataclass
class SocialRules:
    """Weights of the built-in social rules, plus user rules.

    Attributes:
        wasted_time: Weight per time step an agent waits between its actions.
        effort_balance: Weight per unit of standard deviation of actions per agent.
        intricacy: Weight per causal link crossing between agents' streams.
        makespan: Weight per time unit of the plan's makespan (0: not valued).
        undesirable: Undesirable sequences (each with its own weight).
        extra: Further :class:`SocialRule` objects (pluggable rules).
    """

    wasted_time: float = 0.2
    effort_balance: float = 2.0
    intricacy: float = 0.5
    makespan: float = 0.0
    undesirable: list[UndesirableSequence] = field(default_factory=list)
    extra: list[SocialRule] = field(default_factory=list)

    @classmethod
    def none(cls) -> "SocialRules":
        """No social rules at all (plans minimise action cost only)."""
        return cls(wasted_time=0.0, effort_balance=0.0, intricacy=0.0, makespan=0.0)

    def rules(self) -> list[SocialRule]:
        """The active rules (those with a positive weight), built-ins first.

        Returns:
            The rule objects.
        """
        rules: list[SocialRule] = []
        if self.wasted_time > 0:
            rules.append(WastedTime(self.wasted_time))
        if self.effort_balance > 0:
            rules.append(EffortBalance(self.effort_balance))
        if self.intricacy > 0:
            rules.append(Intricacy(self.intricacy))
        if self.makespan > 0:
            rules.append(Makespan(self.makespan))
        rules.extend(rule for rule in self.undesirable if rule.weight > 0)
        rules.extend(rule for rule in self.extra if rule.weight > 0)
        names = [rule.name for rule in rules]
        duplicates = sorted({name for name in names if names.count(name) > 1})
        if duplicates:
            raise DomainError(f"social rule names must be unique; repeated: {duplicates}")
        return rules

    def with_weights(self, **weights: float) -> "SocialRules":
        """Return a copy with some built-in weights changed.

        Args:
            **weights: ``wasted_time``, ``effort_balance``, ``intricacy`` and/or ``makespan``.

        Returns:
            The new configuration.

        Raises:
            DomainError: On an unknown rule name.
        """
        known = {"wasted_time", "effort_balance", "intricacy", "makespan"}
        unknown = sorted(set(weights) - known)
        if unknown:
            raise DomainError(f"unknown social rule weight(s) {unknown}; known: {sorted(known)}")
        values = {
            "wasted_time": self.wasted_time,
            "effort_balance": self.effort_balance,
            "intricacy": self.intricacy,
            "makespan": self.makespan,
        }
        values.update(weights)
        return SocialRules(undesirable=list(self.undesirable), extra=list(self.extra), **values)


def score_plan(plan: "Plan", rules: Sequence[SocialRule]) -> "Plan":
    """Fill a plan's cost breakdown from its action costs and the rules.

    Args:
        plan: The plan (its ``cost`` is replaced).
        rules: The social rules.

    Returns:
        The same plan.
    """
    from planner.plan import CostBreakdown, RuleScore

    plan.cost = CostBreakdown(
        action_cost=sum(action.cost for action in plan.actions),
        rules={rule.name: RuleScore(rule.final(plan), rule.weight) for rule in rules},
    )
    return plan
