"""The person at the console as an operator of the mission runtime.

:class:`ConsoleOperator` is an ``hut_mj.mission.operators.Operator``: the runtime shows it the new
messages and the :class:`~hut_mj.mission.display.Display` every decision, as it shows them to a
simulated or scripted operator. A person answers between decisions, so it also has ``due(time)``:
the runtime takes what the page sent since the last decision at the start of the next one.
:meth:`ConsoleOperator.submit` stamps a command with that decision's time and queues it in one
step, so a check against the time (a veto must come before its proposal runs) is exact even while
a decision is being made.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

from hut_mj.mission.display import Display
from hut_mj.mission.executor import Message
from planner.arbiter import Command


class ConsoleOperator:
    """Commands from the page, handed to the runtime at the next decision.

    Thread-safe: the web server queues checked commands (:meth:`submit`) while the mission's thread calls
    :meth:`observe` and :meth:`due`.

    Args:
        decision_interval: Mission seconds between decisions (when the next one comes).

    Attributes:
        name: ``console`` (the source of its commands).
        display: What the person sees: the display of the last decision (None before it).
        issued: Every command handed to the runtime, with the time it was handed at.

    Raises:
        ValueError: a decision interval that is not a positive number.
    """

    name = "console"

    def __init__(self, decision_interval: float) -> None:
        if not (isinstance(decision_interval, (int, float)) and decision_interval > 0):
            raise ValueError(f"decision_interval must be a positive number of seconds, got {decision_interval!r}")
        self.decision_interval = float(decision_interval)
        self.display: Display | None = None
        self.issued: list[Command] = []
        self._inbox: list[Command] = []
        self._taken: float | None = None  # the time of the last decision that took up the inbox
        self._lock = threading.Lock()

    def reset(self, seed: int) -> None:
        """Start a new mission (a person draws nothing: ``seed`` is not used)."""
        with self._lock:
            self.display, self.issued, self._inbox, self._taken = None, [], [], None

    def next_decision(self) -> float:
        """The mission time of the decision that takes up a command queued now, s: one interval
        after the last decision that took up commands (the one being made counts); before any,
        the second decision (the first, at t=0, makes the plan and takes none)."""
        with self._lock:
            return self._next()

    def _next(self) -> float:  # the first decision is at t=0 and takes none
        return self.decision_interval if self._taken is None else self._taken + self.decision_interval

    def observe(self, time: float, messages: Sequence[Message], display: Display) -> list[Command]:
        """Keep the display the page shows; the person answers through :meth:`due`.

        Returns:
            No commands (they come with :meth:`due`).
        """
        with self._lock:
            self.display = display
        return []

    def submit(self, make: Callable[[float, Display | None], Any]) -> Any:
        """Build, check and queue a command in one step: no decision starts in between.

        Args:
            make: Called with the time of the decision that will take the command up and the
                display the person sees; returns what the page sent (a :class:`Command` is
                queued, anything else is handed back only) or raises to refuse it.

        Returns:
            What ``make`` returned.

        Raises:
            Whatever ``make`` raises (nothing is queued then).
        """
        with self._lock:
            item = make(self._next(), self.display)
            if isinstance(item, Command):
                self._inbox.append(item)
        return item

    def due(self, time: float) -> list[Command]:
        """The commands sent since the last decision, stamped with this decision's time.

        Args:
            time: Mission time of the decision starting now, s.

        Returns:
            The commands, in the order they came; none at the first decision (it makes the
            plan and takes no command): what came before it waits for the second.
        """
        with self._lock:
            if self.display is None:
                return []
            self._taken = float(time)
            due = [replace(c, time=float(time)) for c in self._inbox]
            self._inbox = []
        self.issued.extend(due)
        return due
