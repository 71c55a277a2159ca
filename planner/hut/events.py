"""Events that change a planned HUT mission, and replanning after them.

These replan a *plan*: the actions that started before the event are kept and the state is
rebuilt by executing them (:func:`planner.replan.replan`), as ``hut plan --lose ...`` does. The
mission runtime (``hut_mj.mission``) replans from the observed mission state instead: it
builds a new :class:`~planner.hut.world.HUTWorld` of what has happened and plans from it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from planner.hut.domain import location_cleared
from planner.hut.problem import hut_social_rules
from planner.problem import Problem, StateChange


@dataclass(frozen=True)
class AircraftLost:
    """An aircraft was shot down or crashed: it takes no further part.

    Attributes:
        aircraft: Aircraft name.
    """

    aircraft: str

    def changes(self) -> list[StateChange]:
        """State changes the event makes."""
        return [
            StateChange(self.aircraft, "status", "lost"),
            StateChange(self.aircraft, "airborne", False),
            StateChange(self.aircraft, "missiles", 0),
        ]

    @property
    def lost_agents(self) -> tuple[str, ...]:
        """Agents whose actions in progress do not complete."""
        return (self.aircraft,)

    def describe(self) -> str:
        """One line for summaries."""
        return f"aircraft {self.aircraft} lost"


@dataclass(frozen=True)
class CommFailure:
    """An aircraft lost its data link: it can only fly home (lost-link procedure).

    Attributes:
        aircraft: Aircraft name.
    """

    aircraft: str

    def changes(self) -> list[StateChange]:
        """State changes the event makes."""
        return [StateChange(self.aircraft, "comm_ok", False)]

    @property
    def lost_agents(self) -> tuple[str, ...]:
        """Agents whose actions in progress do not complete (none)."""
        return ()

    def describe(self) -> str:
        """One line for summaries."""
        return f"communication failure on {self.aircraft}"


@dataclass(frozen=True)
class TargetDestroyed:
    """A target turned out to be already destroyed (by another unit); it still needs assessing.

    Attributes:
        target: Target name.
    """

    target: str

    def changes(self) -> list[StateChange]:
        """State changes the event makes."""
        return [
            StateChange(self.target, "detected", True),
            StateChange(self.target, "identified", True),
            StateChange(self.target, "destroyed", True),
        ]

    @property
    def lost_agents(self) -> tuple[str, ...]:
        """Agents whose actions in progress do not complete (none)."""
        return ()

    def describe(self) -> str:
        """One line for summaries."""
        return f"target {self.target} already destroyed"


HUTEvent = AircraftLost | CommFailure | TargetDestroyed


def mission_accomplished(view) -> bool:
    """Whether every target is destroyed and assessed and every location searched.

    Args:
        view: A state view of a HUT problem.

    Returns:
        ``True`` when the mission's goal holds.
    """
    return all(location_cleared(view, {"tl": tl}) for tl in view.get("Mission", "locations"))


def replan_after(problem: Problem, previous, at_time: float, events: Sequence[HUTEvent], config=None):
    """Replan a HUT mission after events observed at ``at_time``.

    Args:
        problem: The HUT problem.
        previous: The plan being executed (:class:`~planner.plan.Plan`).
        at_time: When the events are observed.
        events: :class:`AircraftLost`, :class:`CommFailure`, :class:`TargetDestroyed` events.
        config: Search configuration (default: the HUT social rules).

    Returns:
        The :class:`~planner.search.PlanningResult` of the new search.
    """
    from planner.replan import replan
    from planner.search import SearchConfig

    changes = [change for event in events for change in event.changes()]
    lost = [agent for event in events for agent in event.lost_agents]
    return replan(problem, previous, at_time, changes, lost, config or SearchConfig(social=hut_social_rules()))
