"""Search-node data: pending task instances, the timings a node keeps, its trail records, and
the upkeep of the pending network."""

from __future__ import annotations

from typing import Any, NamedTuple

from planner.plan import PlannedAction


class Pending:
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

    def replace(self, preds: frozenset[int], not_before: float) -> "Pending":
        return Pending(self.id, self.key, self.name, self.args, preds, not_before, self.lb, self.is_action)


# An agent's stream so far, as a tuple ``(end, count, recent)``: when it is free, how many
# actions it has, its latest actions (as many as the social rules look back).
Track = tuple[float, int, tuple[PlannedAction, ...]]

# Timing of one dynamic fact, as a tuple ``(writer, writer_end, readers_end, writer_agents)``:
# index of its last writer (-1: the initial state), when that write ended, when the last reader
# since then ends, and the writer's agents.
AttrTime = tuple[int, float, float, tuple[str, ...]]


class Decomposition(NamedTuple):
    """Trail record of a decomposition (or of a goal found already achieved).

    A named tuple (cheap to create on every decomposition); action records on the trail are
    plain ``(planned, links)`` tuples, which ``isinstance(record, Decomposition)`` tells apart.
    """

    task_id: int
    method: tuple[str, tuple[tuple[str, Any], ...]] | None
    children: tuple[int, ...]
    ordering: tuple[tuple[int, int], ...]
    names: tuple[tuple[str, tuple[Any, ...]], ...]


class Node:
    """A search node: state, pending network, schedule, costs and the trail to the root."""

    __slots__ = (
        "dynamic", "agenda", "tracks", "times", "g", "penalties", "social", "h", "hd", "hd_reads", "ha",
        "trail", "n_actions", "next_id", "depth", "cache", "expanded", "effort", "extra",
    )

    def __init__(self) -> None:
        self.cache: dict[Any, Any] | None = None
        self.expanded: list["Node"] | None = None
        self.extra: float | None = None  # partial bounds of non-monotone rules, once computed
        self.ha: float | None = None  # the domain's agenda bound, once computed (see prunable)

    def bound(self) -> float:
        """Action cost so far + weighted monotone penalties so far + pending lower bounds."""
        return self.g + self.h + self.hd + (self.ha or 0.0) + self.social


def finish_in_agenda(
    agenda: tuple[Pending, ...], position: int, task_id: int, finish: float, replacement: tuple[int, ...]
) -> tuple[Pending, ...]:
    """Remove a processed task from the pending network.

    Args:
        agenda: The pending tasks, in canonical order.
        position: Index of the processed task in ``agenda``.
        task_id: Its id.
        finish: When it finishes (successors start no earlier when it has no children).
        replacement: Ids of its children, which its successors wait for instead.

    Returns:
        The agenda without the task, its successors waiting for ``replacement``, or, when that
        is empty, only for ``finish``.
    """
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
