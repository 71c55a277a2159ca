"""The person at the console as an operator of the mission runtime.

:class:`ConsoleOperator` is an ``hut_mj.mission.operators.Operator``: the runtime shows it the new
messages and the :class:`~hut_mj.mission.display.Display` every decision, as it shows them to a
simulated or scripted operator. A person answers between decisions, so it also has ``due(time)``:
the runtime takes what the page sent since the last decision at the start of the next one.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import replace

from hut_mj.mission.display import Display
from hut_mj.mission.executor import Message
from planner.arbiter import Command


class ConsoleOperator:
    """Commands from the page, handed to the runtime at the next decision.

    Thread-safe: the web server :meth:`push` es checked commands while the mission's thread calls
    :meth:`observe` and :meth:`due`.

    Attributes:
        name: ``console`` (the source of its commands).
        display: What the person sees: the display of the last decision (None before it).
        issued: Every command handed to the runtime, with the time it was handed at.
    """

    name = "console"

    def __init__(self) -> None:
        self.display: Display | None = None
        self.issued: list[Command] = []
        self._inbox: list[Command] = []
        self._lock = threading.Lock()

    def reset(self, seed: int) -> None:
        """Start a new mission (a person draws nothing: ``seed`` is not used)."""
        with self._lock:
            self.display, self.issued, self._inbox = None, [], []

    def observe(self, time: float, messages: Sequence[Message], display: Display) -> list[Command]:
        """Keep the display the page shows; the person answers through :meth:`due`.

        Returns:
            No commands (they come with :meth:`due`).
        """
        with self._lock:
            self.display = display
        return []

    def push(self, command: Command) -> None:
        """Queue a command the page sent (checked by ``hut_mj.console.commands``)."""
        with self._lock:
            self._inbox.append(command)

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
            due = [replace(c, time=float(time)) for c in self._inbox]
            self._inbox = []
        self.issued.extend(due)
        return due
