"""Timed streams and causal links: an applied action is placed on its agents' streams, as early
as its agents, its ordering predecessors and the facts it reads and writes allow, linked to the
actions that wrote what it reads, and scored by the monotone social rules."""

from __future__ import annotations

from typing import Any

from planner.plan import CausalLink, PlannedAction
from planner.problem import Key
from planner.search.nodes import Node, Pending, finish_in_agenda
from planner.social import SocialRule, StepContext


class Scheduler:
    """Appends actions to the timed per-agent streams of search nodes.

    Args:
        monotone: The monotone social rules, in the order of a node's penalties.
        history: How many latest actions of each stream the social rules look back at.
    """

    def __init__(self, monotone: list[SocialRule], history: int) -> None:
        self.monotone = monotone
        self.history = history
        self._fact_names: dict[Key, str] = {}

    def append(
        self,
        node: Node,
        position: int,
        pending: Pending,
        agents: tuple[str, ...],
        cost: float,
        duration: float,
        reads: set[Key],
        writes: set[Key],
        dynamic: dict[Key, Any],
    ) -> Node:
        """The child of ``node`` that performs the action ``pending``.

        The action starts once its agents are free, ``pending.not_before`` has passed, the facts
        it reads have been written and earlier readers and writers of the facts it writes have
        finished.

        Args:
            node: The node the action is applied in.
            position: Index of ``pending`` in the node's agenda.
            pending: The action's task instance.
            agents: The agents whose streams it occupies.
            cost: Its cost.
            duration: Its duration.
            reads: Facts its preconditions and effects read.
            writes: Facts its effects write.
            dynamic: The dynamic facts after its effects.

        Returns:
            The child: state, streams, fact timings, cost, penalties, trail and agenda updated;
            its lower-bound fields (``h``, ``hd``, ``effort``) are left to the caller.
        """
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
        child = Node()
        child.dynamic = dynamic
        child.tracks = new_tracks
        child.times = new_times
        child.g = node.g + cost
        child.penalties = penalties
        child.social = social
        child.n_actions = index + 1
        child.next_id = node.next_id
        child.depth = node.depth + 1
        child.trail = ((planned, links), node.trail)
        child.agenda = finish_in_agenda(node.agenda, position, pending.id, end, ())
        return child

    def _fact_name(self, key: Key) -> str:
        """``"entity.attribute"`` for a fact key (cached: links name their facts)."""
        name = self._fact_names[key] = f"{key[0]}.{key[1]}"
        return name
