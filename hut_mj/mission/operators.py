"""Operators of the mixed-initiative mission: scripted and simulated stand-ins for the paper's
15 human participants.

The runtime calls, once per 1 s decision, ``commands = operator.observe(time, messages,
display)``: ``messages`` are the executor's new ``Message`` objects since the last call,
``display`` is what the operator sees (:class:`hut_mj.mission.display.Display`). The operator
answers with ``planner.arbiter.Command`` objects whose ``time`` is when each takes effect
(at or after ``time``: its reaction delay); the runtime holds them until then. A veto that
arrives after its proposal's deadline is rejected by the arbiter ("window closed"): that is how
slow operators miss veto windows.

Two kinds of operator (both satisfy :class:`Operator`):

* :class:`ScriptedOperator` - commands read from a file (a JSON list or JSON Lines), validated
  as a whole before anything runs; :func:`load_script` and :func:`write_script` read and write
  the format, so a session's commands replay exactly.
* :class:`SimulatedOperator` - a model of a human supervisor built from human-factors numbers
  (``docs/operators.md`` lists every parameter and its source):

  - **reaction times**: answering an announcement is a system-monitoring response, log-normal
    with the AF-MATB mean 1.98 s and SD 1.34 s; reacting to a threat alert follows the MIT
    Lincoln Laboratory DEGAS heuristic pilot model (``mit-ll/degas-pilotmodel``,
    ``HeuristicOperatorModelR6.m``): initial delay exponential with mean 5 s, coordination
    delay Gamma(k = 5.5, theta = 2.0 s) (mean 11 s), execution delay exponential with mean
    3 s;
  - **attention** is a single server with a first-come first-served queue (Cummings et al.,
    supervisory control of multiple UAVs): announcements and alerts that need a response wait
    their turn; utilisation is the busy fraction over a sliding window plus the load of the
    operator's other tasks (flying the MAV), and above 70 % judgement degrades;
  - **judgement** of an announcement follows the rules of :func:`assess_proposal`, made on the
    operator's own 2D map (the display's threats) and the hit model; the chance of judging it
    right falls with time pressure (little of its window left when it is served) and with
    utilisation above 70 %; errors are mostly failures to disallow (Olson & Sarter: under time
    pressure pilots shift from management by consent to management by exception and often
    fail to stop bad automation actions);
  - **following mode**: launches wait for ``authorize``; the operator authorises those it
    judges good and vetoes the others; the UAVs do not replan, so a critical target left
    standing with no strike on it (a miss, a lost striker) is noticed after a DEGAS initial
    delay and given to the nearest armed aircraft (``strike``, UAV_ZDs first) after the
    coordination and execution delays;
  - **alerts**: after its reaction time the operator sends an aircraft that its own command led
    into danger back to its plan (``resume``: the plan's routes avoid the threats), and sends
    any other warned aircraft (``goto``) to a point clear of the threat, where its interrupted
    action resumes; or it ignores the warning, with a probability that grows with its risk
    tendency;
  - **risky shortcuts** (paper Fig. 13(h): the MAV flew a high-risk course from the 75th
    second and recovered after the UAVs' warnings from about the 105th): with a probability
    per mission, once, the operator sends an aircraft straight to its next planned place,
    ignoring the threats on the way; an alert about it then makes it correct course.

  Three presets (:data:`PRESETS`: ``careful``, ``hurried``, ``risk-taking``) and
  :func:`population`, operators drawn around them for the paper's 15 participants.

Every random draw of a simulated operator comes from its own ``numpy.random.RandomState``,
seeded by :meth:`SimulatedOperator.reset` from the mission seed and the operator's name: the
same seed, messages and displays give the same commands.
"""

from __future__ import annotations

import json
import math
import re
import zlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from hut_mj import situation
from hut_mj.mission.display import Display
from hut_mj.mission.world import PLACES, TARGETS, TEAM
from hut_mj.outputs import write_atomic
from hut_mj.suite import mission as mission_suite
from planner.arbiter import COMMAND_KINDS, MODES, PROPOSAL_KINDS, Command, Proposal

if TYPE_CHECKING:
    from hut_mj.mission.executor import Message

#: The aircraft a command may direct (the task locations a ``search`` and the targets a
#: ``strike`` may name are ``hut_mj.mission.world.PLACES`` and ``TARGETS``).
AIRCRAFT: tuple[str, ...] = tuple(name for name, _, _ in TEAM)

#: The keys each command kind needs in a script (besides ``time`` and ``kind``; ``source`` is
#: optional everywhere).
SCRIPT_KEYS: dict[str, tuple[str, ...]] = {
    "mode": ("mode",),
    "veto": ("proposal",),
    "accept": ("proposal",),
    "authorize": ("proposal",),
    "goto": ("aircraft", "x", "y"),
    "search": ("aircraft", "place"),
    "strike": ("aircraft", "target"),
    "hold": ("aircraft",),
    "return": ("aircraft",),
    "resume": ("aircraft",),
}
assert set(SCRIPT_KEYS) == set(COMMAND_KINDS), "SCRIPT_KEYS must cover planner.arbiter.COMMAND_KINDS"

#: [design] How long an aircraft stays on its station, s, when the operator weighs a task's
#: risk there (the searches and identifications of the HUT plan take about a minute).
DWELL = 60.0
#: [design] Share of the misjudgements of a *good* announcement that are vetoes, with time to
#: spare; the others let it pass. It falls linearly to 0 at full time pressure: under time
#: pressure errors are failures to disallow (Olson & Sarter), a good announcement is let through.
FALSE_ALARM_SHARE = 0.2
#: [design] Seconds after its command takes effect during which further alerts about the same
#: aircraft are taken as the same warning (the operator waits to see the aircraft turn).
ALERT_SETTLE = 10.0
#: [design] Seconds during which an operator that chose to ignore a warning ignores the same
#: aircraft's repeated warnings (complacency); the next one after that is weighed afresh.
IGNORE_SPAN = 15.0
#: [design] How far beyond the threat's radar range the escape point of an alert lies, m.
ESCAPE_MARGIN = 500.0
#: [design] Look-ahead points along the course where the operator looks for the threat an
#: alert is about, m (the alert's Ts is "at the aircraft or ahead of it").
LOOK_AHEAD = (0.0, 500.0, 1000.0)
#: [design] Bearings tried around the direction straight away from the threat for the escape
#: point, deg; the one with the least lethal threat wins (ties: the first).
ESCAPE_BEARINGS = (0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0)
#: [design] A shortcut is not taken to a place the aircraft is already this close to, m.
SHORTCUT_MIN = 1000.0
#: [design] Following mode: after commanding a strike on a target, the operator waits this long,
#: s, before it gives the target to another aircraft.
RETASK_AGAIN = 90.0
#: [design] A replan that ends this much later than the current plan, s, when the current
#: plan can still run, is a needless reallocation.
REPLAN_SLACK = 10.0
#: [design] The ignore probability of an alert is this times the risk tendency.
ALERT_IGNORE_SCALE = 0.5

_LABEL = re.compile(r"^\s*[A-Za-z_]\w*\((.*)\)\s*$")


# ----------------------------------------------------------------------------- the protocol


@runtime_checkable
class Operator(Protocol):
    """What the mission runtime drives: a person at the console, a script or a model.

    Attributes:
        name: The operator's name (the ``source`` of its commands).
    """

    name: str

    def reset(self, seed: int) -> None:
        """Start a new mission; ``seed`` seeds every random draw of the mission."""

    def observe(self, time: float, messages: Sequence[Message], display: Display) -> list[Command]:
        """One decision: read the new messages and the display, answer with commands.

        Args:
            time: Mission time of the decision, s.
            messages: The executor's new messages since the last call.
            display: What the operator sees now.

        Returns:
            Commands, each with the time it takes effect (at or after ``time``).
        """


# An operator that answers between decisions (a person at the console, ``hut_mj.console``) may
# also have ``due(time) -> list[Command]``: the runtime calls it at the start of every decision,
# so what the person sent since the last one takes effect at this decision, time ``time``.


# ----------------------------------------------------------------------------- scripts


class ScriptError(ValueError):
    """An operator script that cannot be used; ``errors`` lists every problem found (each line
    names the file, the entry and the fix)."""

    def __init__(self, errors: Sequence[str]):
        self.errors = list(errors)
        shown = self.errors[:20]
        more = len(self.errors) - len(shown)
        text = "\n".join(shown) + (f"\n... and {more} more" if more > 0 else "")
        super().__init__(text)


def _describe(value: Any) -> str:
    """A value and its JSON type, for error messages."""
    names = {bool: "a boolean", int: "a number", float: "a number", str: "a string",
             list: "a list", dict: "an object", type(None): "null"}
    return f"{names.get(type(value), type(value).__name__)} {json.dumps(value) if _jsonable(value) else repr(value)}"


def _jsonable(value: Any) -> bool:
    try:
        json.dumps(value, allow_nan=False)
    except (TypeError, ValueError):
        return False
    return True


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_value(key: str, value: Any, where: str, kind: str) -> str | None:
    """The error of one key's value in a script entry, or ``None`` when it is right."""
    if key == "time":
        if not _is_number(value) or not math.isfinite(value) or value < 0:
            return (f"{where} ({kind}): 'time' must be a finite number >= 0 (seconds of mission time when "
                    f"the command takes effect), got {_describe(value)}")
    elif key == "proposal":
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            return (f"{where} ({kind}): 'proposal' must be a whole number >= 0 (the id of the proposal it "
                    f"answers, as the log's proposal message shows it), got {_describe(value)}")
    elif key in ("x", "y"):
        if not _is_number(value) or not math.isfinite(value):
            return f"{where} ({kind}): {key!r} must be a finite number (metres), got {_describe(value)}"
    elif key == "source":
        if not isinstance(value, str) or not value:
            return f"{where} ({kind}): 'source' must be a non-empty string (who sent it), got {_describe(value)}"
    else:
        allowed = {"aircraft": AIRCRAFT, "mode": MODES, "place": PLACES, "target": TARGETS}[key]
        if not isinstance(value, str):
            return (f"{where} ({kind}): {key!r} must be a string, one of {', '.join(allowed)}; "
                    f"got {_describe(value)}")
        if value not in allowed:
            return f"{where} ({kind}): unknown {key} {value!r}; use one of {', '.join(allowed)}"
    return None


def entry_command(entry: Any, where: str) -> tuple[Command | None, list[str]]:
    """One script entry (or a command from the console's page) as a command, or the list of
    what is wrong with it.

    Args:
        entry: The decoded JSON value.
        where: ``"FILE: entry I"``, the prefix of every error.

    Returns:
        (the command or ``None``, the errors).
    """
    if not isinstance(entry, dict):
        return None, [f"{where}: must be a JSON object such as "
                      f"{{\"time\": 30, \"kind\": \"hold\", \"aircraft\": \"MAV\"}}, got {_describe(entry)}"]
    errors: list[str] = []
    kind = entry.get("kind")
    known_kind = isinstance(kind, str) and kind in SCRIPT_KEYS
    if "kind" not in entry:
        errors.append(f"{where}: missing key 'kind'; add one of {', '.join(COMMAND_KINDS)}")
    elif not known_kind:
        errors.append(f"{where}: unknown kind {kind!r}; use one of {', '.join(COMMAND_KINDS)}")
    label = kind if known_kind else "?"
    if "time" not in entry:
        errors.append(f"{where} ({label}): missing key 'time'; add the mission time (s) when it takes effect")
    every_key = {"time", "kind", "source"} | {key for keys in SCRIPT_KEYS.values() for key in keys}
    if known_kind:
        needed = SCRIPT_KEYS[kind]
        allowed = {"time", "kind", "source", *needed}
        for key in needed:
            if key not in entry:
                errors.append(f"{where} ({kind}): missing key {key!r}; a {kind} needs {', '.join(needed)}")
        for key in entry:
            if key not in allowed:
                errors.append(f"{where} ({kind}): unknown key {key!r} for a {kind}; its keys are time, kind, "
                              f"{', '.join(needed)} (and optionally source)")
    else:
        for key in entry:
            if key not in every_key:
                errors.append(f"{where}: unknown key {key!r}; command keys are {', '.join(sorted(every_key))}")
    for key, value in entry.items():
        if key in every_key and key != "kind":
            problem = _check_value(key, value, where, label)
            if problem is not None:
                errors.append(problem)
    if errors:
        return None, errors
    command = Command(time=float(entry["time"]), kind=kind, aircraft=entry.get("aircraft"),
                      proposal=entry.get("proposal"), mode=entry.get("mode"),
                      x=None if "x" not in entry else float(entry["x"]),
                      y=None if "y" not in entry else float(entry["y"]),
                      place=entry.get("place"), target=entry.get("target"),
                      source=entry.get("source", "script"))
    return command, []


def _is_jsonl(path: Path) -> bool:
    return path.suffix.lower() == ".jsonl"


def parse_script(text: str, path: str | Path = "<script>") -> list[Command]:
    """The commands of a script's text (see :func:`load_script` for the format).

    Args:
        text: The file's content.
        path: Its name, for the messages; a ``.jsonl`` suffix means JSON Lines.

    Returns:
        The commands, in file order.

    Raises:
        ScriptError: malformed JSON (with line and column) or any invalid entry; every
            problem is listed.
    """
    commands, errors = parse_entries(text, path)
    if errors:
        raise ScriptError(errors)
    return commands


def parse_entries(text: str, path: str | Path = "<script>") -> tuple[list[Command], list[str]]:
    """The valid commands of a script's text and the problems of the others (a JSON Lines
    script's malformed lines are problems of their own; a JSON list that does not parse is one
    problem for the whole file).

    Args:
        text: The file's content.
        path: Its name, for the messages; a ``.jsonl`` suffix means JSON Lines.

    Returns:
        (the valid commands in file order, every problem found).

    Raises:
        ScriptError: a JSON list script that is malformed or not a list (nothing in it can be
            used).
    """
    path = Path(path)
    entries: list[tuple[str, Any]] = []
    errors: list[str] = []
    if _is_jsonl(path):
        for lineno, line in enumerate(text.splitlines(), 1):
            if not line.strip():
                continue
            try:
                value = json.loads(line)
            except json.JSONDecodeError as error:
                errors.append(f"{path}: line {lineno}, column {error.colno}: malformed JSON ({error.msg}); each "
                              f"line of a .jsonl script is one JSON object such as "
                              f"{{\"time\": 30, \"kind\": \"veto\", \"proposal\": 3}}")
                continue
            entries.append((f"{path}: entry {len(entries)} (line {lineno})", value))
    else:
        try:
            value = json.loads(text)
        except json.JSONDecodeError as error:
            raise ScriptError([f"{path}: line {error.lineno}, column {error.colno}: malformed JSON ({error.msg}); "
                               f"a script is a JSON list of command objects, or JSON Lines (one object a "
                               f"line) with the .jsonl suffix"]) from None
        if not isinstance(value, list):
            raise ScriptError([f"{path}: a script must be a JSON list of command objects such as "
                               f"[{{\"time\": 30, \"kind\": \"veto\", \"proposal\": 3}}], got {_describe(value)}"])
        entries = [(f"{path}: entry {index}", item) for index, item in enumerate(value)]
    commands: list[Command] = []
    for where, value in entries:
        command, problems = entry_command(value, where)
        errors.extend(problems)
        if command is not None:
            commands.append(command)
    return commands, errors


def load_script(path: str | Path) -> list[Command]:
    """Read an operator script.

    The format: a JSON list of objects, or JSON Lines (one object a line, blank lines skipped)
    when the name ends in ``.jsonl``. Each object has ``time`` (s, finite, >= 0: when it takes
    effect), ``kind`` (one of ``planner.arbiter.COMMAND_KINDS``), the keys of its kind
    (:data:`SCRIPT_KEYS`: ``mode``; ``proposal`` for veto/accept/authorize; ``aircraft``, ``x``,
    ``y`` for goto; ``aircraft`` and ``place`` for search, ``aircraft`` and ``target`` for
    strike; ``aircraft`` for hold and return) and optionally ``source`` (default
    ``"script"``). The whole file is checked before anything runs.

    Args:
        path: The file.

    Returns:
        The commands, in file order.

    Raises:
        ScriptError: a missing or unreadable file, malformed JSON (line and column), an
            unknown kind, a missing or unknown key, a wrong type, a non-finite or negative
            time, an unknown aircraft, mode, place or target; each error names the file, the
            entry index and the fix.
    """
    return parse_script(_read_text(Path(path)), path)


def _read_text(path: Path) -> str:
    """A script file's text, or a ScriptError that says why it cannot be read."""
    if not path.exists():
        raise ScriptError([f"{path}: no such operator script; give the path of a JSON list of commands (.json) "
                           f"or of JSON Lines (.jsonl)"])
    if not path.is_file():
        raise ScriptError([f"{path}: is not a file; give the path of a JSON (.json) or JSON Lines (.jsonl) "
                           f"operator script"])
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as error:
        raise ScriptError([f"{path}: not UTF-8 text ({error.reason} at byte {error.start}); save the script as "
                           f"UTF-8 JSON"]) from None
    except OSError as error:
        raise ScriptError([f"{path}: cannot be read ({error.strerror}); check its permissions"]) from None
    return text


def write_script(commands: Iterable[Command], path: str | Path) -> Path:
    """Write commands as an operator script (atomically), so a session's commands replay.

    JSON Lines when ``path`` ends in ``.jsonl``, else a JSON list with one command a line.
    Times and points are written exactly (``repr`` of the floats), so :func:`load_script`
    gives back equal commands.

    Args:
        commands: The commands (e.g. the ``issued`` list of an operator, or the commands a
            mission log recorded).
        path: The file to write.

    Returns:
        The path written.

    Raises:
        ScriptError: a command the format cannot hold (an unknown kind, aircraft, mode, place
            or target, a missing field, a non-finite time or point); nothing is written.
    """
    path = Path(path)
    rows: list[dict[str, Any]] = []
    errors: list[str] = []
    for index, command in enumerate(commands):
        if not isinstance(command, Command):
            errors.append(f"{path}: command {index}: must be a planner.arbiter.Command, got {type(command).__name__}")
            continue
        row = command.to_dict()
        _, problems = entry_command(row, f"{path}: command {index}")
        errors.extend(problems)
        rows.append(row)
    if errors:
        raise ScriptError(errors)
    lines = [json.dumps(row, allow_nan=False) for row in rows]
    if _is_jsonl(path):
        text = "".join(line + "\n" for line in lines)
    else:
        text = "[\n" + ",\n".join("  " + line for line in lines) + ("\n" if lines else "") + "]\n"
    return write_atomic(path, text)


class ScriptedOperator:
    """An operator that sends the commands of a script at their times.

    ``observe(time, ...)`` returns the commands due by the next decision (``command.time <=
    time + lead``) that it has not returned yet, with their own times, in time order (file
    order among equal times): the runtime takes a command up at the first decision at or after
    its time, so a command at t = 30 s acts at the decision of 30 s. Messages and the display
    are not read. A mission's ``commands.json`` (``MissionRun.received``) replays it exactly.

    Args:
        path: The script (see :func:`load_script`); validated here, before anything runs.
        lead: The mission's decision interval, s (the mission suite's is 1 s).
        lenient: Skip the entries that cannot be used (a JSON Lines script's malformed lines
            included) instead of refusing the script; each is kept in ``problems``, which the
            runtime logs as a rejection at the mission's start.

    Attributes:
        problems: The entries skipped, each with its file, line and fix (lenient only).

    Raises:
        ScriptError: the script cannot be used (every problem listed); lenient: only a file
            that cannot be read, or a JSON list that does not parse.
        ValueError: a lead that is not a finite number > 0.
    """

    def __init__(self, path: str | Path, lead: float = 1.0, lenient: bool = False):
        if not _is_number(lead) or not math.isfinite(lead) or lead <= 0:
            raise ValueError(f"lead must be the decision interval in seconds (> 0), got {lead!r}")
        self.lead = float(lead)
        self.path = Path(path)
        self.name = f"scripted:{self.path}"
        if lenient:
            commands, self.problems = parse_entries(_read_text(self.path), self.path)
        else:
            commands, self.problems = load_script(self.path), []
        self.commands: tuple[Command, ...] = tuple(sorted(commands, key=lambda c: c.time))
        self.issued: list[Command] = []
        self._next = 0

    @classmethod
    def from_commands(cls, commands: Iterable[Command], name: str = "scripted") -> ScriptedOperator:
        """A scripted operator from commands in memory (checked as a script would be).

        Args:
            commands: The commands.
            name: The operator's name.

        Returns:
            The operator.

        Raises:
            ScriptError: a command the script format cannot hold.
        """
        commands = list(commands)
        errors: list[str] = []
        for index, command in enumerate(commands):
            if not isinstance(command, Command):
                errors.append(f"{name}: command {index}: must be a planner.arbiter.Command, got "
                              f"{type(command).__name__}")
                continue
            errors.extend(entry_command(command.to_dict(), f"{name}: command {index}")[1])
        if errors:
            raise ScriptError(errors)
        operator = cls.__new__(cls)
        operator.lead = 1.0
        operator.problems = []
        operator.path = Path(name)
        operator.name = name
        operator.commands = tuple(sorted(commands, key=lambda c: c.time))
        operator.issued = []
        operator._next = 0
        return operator

    def reset(self, seed: int) -> None:
        """Rewind to the script's start (a script draws nothing: ``seed`` is not used)."""
        self._next = 0
        self.issued = []

    def observe(self, time: float, messages: Sequence[Message], display: Display) -> list[Command]:
        """The commands due by the next decision not returned yet.

        Args:
            time: Mission time, s.
            messages: Not read.
            display: Not read.

        Returns:
            The due commands, with their own times.
        """
        due: list[Command] = []
        horizon = float(time) + self.lead + 1e-9
        while self._next < len(self.commands) and self.commands[self._next].time <= horizon:
            due.append(self.commands[self._next])
            self._next += 1
        self.issued.extend(due)
        return due


# ----------------------------------------------------------------------------- parameters


@dataclass(frozen=True)
class OperatorParams:
    """The parameters of a simulated operator (sources in ``docs/operators.md``).

    Attributes:
        judge_mean, judge_sd: Time to read, judge and answer an announcement, s: log-normal
            with this mean and SD (AF-MATB system-monitoring responses: 1.98 s, SD 1.34 s).
        notice_mean: Time before an alert is taken up, s: exponential with this mean (DEGAS
            initial delay, mean 5 s).
        coordination_shape, coordination_scale: Time to decide where to send the aircraft, s:
            Gamma(k, theta) (DEGAS coordination delay, k = 5.5, theta = 2.0 s).
        execution_mean: Time to enter a directing command, s: exponential with this mean
            (DEGAS execution delay, mean 3 s).
        lapse: Probability that a message needing a response is not noticed at all (AF-MATB:
            26 timeouts in 90 system-monitoring events under multi-tasking, 0.29, is the
            heavy-load end).
        background_load: Utilisation taken by the operator's other tasks (flying the MAV),
            0..1 (Cummings et al.: 50-60 % total is best, above ~70 % degrades).
        base_accuracy: Probability of judging an announcement right with time to spare and
            utilisation at most ``load_threshold``.
        comfort_time: Seconds of window the operator wants for a calm judgement; with less
            left when it is served, time pressure rises linearly to 1 at no time left
            (Olson & Sarter).
        pressure_loss: Accuracy lost at full time pressure.
        load_loss: Accuracy lost at utilisation 1 (linear from ``load_threshold``).
        min_p_hit: The lowest single-missile hit probability the operator lets a launch go
            at (the hit model, P = 0.9 (1 - d / 4 km)^0.5).
        risk_tolerance: The kill probability the operator accepts for a leg: a detour that
            saves less is needless.
        station_tolerance: The kill probability it accepts for the MAV on a station for
            ``DWELL`` s (tasks and replans that send it there).
        risk_tendency: 0..1; the probability of a risky shortcut per mission, and twice the
            probability of ignoring an alert (``ALERT_IGNORE_SCALE``).
        accept_good: Answer an announcement judged good with ``accept`` (management by
            consent, runs it at once) rather than letting its window run out (management by
            exception).
        load_window: The sliding window of utilisation, s.
        load_threshold: Utilisation above which judgement degrades (Cummings et al.: ~0.7).
        shortcut_window: When the shortcut comes, s: uniform over this interval (paper
            Fig. 13(h): from the 75th second).
        shortcut_mav: Probability that the shortcut is the MAV's (else one of the UAVs').
    """

    judge_mean: float
    judge_sd: float
    notice_mean: float
    coordination_shape: float
    coordination_scale: float
    execution_mean: float
    lapse: float
    background_load: float
    base_accuracy: float
    comfort_time: float
    pressure_loss: float
    load_loss: float
    min_p_hit: float
    risk_tolerance: float
    station_tolerance: float
    risk_tendency: float
    accept_good: bool
    load_window: float = 60.0
    load_threshold: float = 0.7
    shortcut_window: tuple[float, float] = (60.0, 180.0)
    shortcut_mav: float = 0.75

    def __post_init__(self) -> None:
        problems: list[str] = []
        for name in ("judge_mean", "notice_mean", "coordination_shape", "coordination_scale",
                     "execution_mean", "comfort_time", "load_window"):
            value = getattr(self, name)
            if not _is_number(value) or not math.isfinite(value) or value <= 0:
                problems.append(f"{name} must be a finite number > 0, got {value!r}")
        if not _is_number(self.judge_sd) or not math.isfinite(self.judge_sd) or self.judge_sd < 0:
            problems.append(f"judge_sd must be a finite number >= 0, got {self.judge_sd!r}")
        for name in ("lapse", "background_load", "base_accuracy", "pressure_loss", "load_loss", "min_p_hit",
                     "risk_tolerance", "station_tolerance", "risk_tendency", "shortcut_mav"):
            value = getattr(self, name)
            if not _is_number(value) or not 0.0 <= value <= 1.0:
                problems.append(f"{name} must be a probability in [0, 1], got {value!r}")
        if not _is_number(self.load_threshold) or not 0.0 <= self.load_threshold < 1.0:
            problems.append(f"load_threshold must be in [0, 1), got {self.load_threshold!r}")
        if not isinstance(self.accept_good, bool):
            problems.append(f"accept_good must be True or False, got {self.accept_good!r}")
        window = self.shortcut_window
        if (not isinstance(window, tuple) or len(window) != 2 or not all(_is_number(v) and math.isfinite(v)
                                                                          for v in window)
                or not 0 <= window[0] <= window[1]):
            problems.append(f"shortcut_window must be a (start, end) tuple of times with 0 <= start <= end, "
                            f"got {window!r}")
        if problems:
            raise ValueError("invalid OperatorParams: " + "; ".join(problems))

    @property
    def shortcut_probability(self) -> float:
        """Probability of one risky shortcut in a mission (the risk tendency)."""
        return self.risk_tendency

    @property
    def alert_ignore(self) -> float:
        """Probability of ignoring an alert (``ALERT_IGNORE_SCALE`` x the risk tendency)."""
        return ALERT_IGNORE_SCALE * self.risk_tendency

    def reaction_stats(self, kind: str) -> tuple[float, float]:
        """The stated mean and SD of a reaction time, s.

        Args:
            kind: ``judge`` (answer an announcement), ``notice``, ``coordination``,
                ``execution`` (the DEGAS phases) or ``alert`` (their sum: the whole response
                to an alert with nothing else queued).

        Returns:
            (mean, standard deviation).

        Raises:
            ValueError: an unknown kind (the message lists them).
        """
        k, theta = self.coordination_shape, self.coordination_scale
        stats = {
            "judge": (self.judge_mean, self.judge_sd),
            "notice": (self.notice_mean, self.notice_mean),
            "coordination": (k * theta, math.sqrt(k) * theta),
            "execution": (self.execution_mean, self.execution_mean),
        }
        if kind == "alert":
            mean = self.notice_mean + k * theta + self.execution_mean
            sd = math.sqrt(self.notice_mean ** 2 + k * theta ** 2 + self.execution_mean ** 2)
            return mean, sd
        if kind not in stats:
            raise ValueError(f"unknown reaction {kind!r}; choose one of {', '.join(REACTIONS)}")
        return stats[kind]


#: The reaction times :meth:`SimulatedOperator.sample_reaction` draws.
REACTIONS = ("judge", "notice", "coordination", "execution", "alert")

#: The named operators. Values marked as sourced come from the human-factors work in
#: ``docs/operators.md``; the rest are [design] choices documented there.
PRESETS: dict[str, OperatorParams] = {
    # sourced timings as published; consent-minded, accurate, cautious
    "careful": OperatorParams(
        judge_mean=1.98, judge_sd=1.34,                                  # AF-MATB monitoring
        notice_mean=5.0, coordination_shape=5.5, coordination_scale=2.0, execution_mean=3.0,  # DEGAS
        lapse=0.02, background_load=0.30,
        base_accuracy=0.95, comfort_time=6.0, pressure_loss=0.30, load_loss=0.50,
        min_p_hit=0.60, risk_tolerance=0.005, station_tolerance=0.05, risk_tendency=0.05, accept_good=True),
    # quick and shallow, busy with other tasks, manages by exception
    "hurried": OperatorParams(
        judge_mean=1.5, judge_sd=1.0,
        notice_mean=5.0, coordination_shape=5.5, coordination_scale=1.0, execution_mean=2.0,
        lapse=0.10, background_load=0.55,
        base_accuracy=0.85, comfort_time=10.0, pressure_loss=0.60, load_loss=0.60,
        min_p_hit=0.45, risk_tolerance=0.015, station_tolerance=0.08, risk_tendency=0.20, accept_good=False),
    # accepts long shots and exposure, takes shortcuts, slow to heed warnings
    "risk-taking": OperatorParams(
        judge_mean=1.98, judge_sd=1.34,
        notice_mean=5.0, coordination_shape=5.5, coordination_scale=2.5, execution_mean=3.0,
        lapse=0.05, background_load=0.35,
        base_accuracy=0.90, comfort_time=6.0, pressure_loss=0.30, load_loss=0.50,
        min_p_hit=0.35, risk_tolerance=0.05, station_tolerance=0.20, risk_tendency=0.70, accept_good=True),
}


# ----------------------------------------------------------------------------- judgement


def hit_probability(distance: float) -> float:
    """One missile's hit probability at ``distance`` m (the mission suite's hit model).

    Args:
        distance: Launch distance to the target, m.

    Returns:
        0.9 (1 - d / 4 km)^0.5 inside the 4 km range, 0 beyond it.
    """
    if not math.isfinite(distance) or distance >= mission_suite.MISSILE_RANGE:
        return 0.0
    return mission_suite.HIT_PROBABILITY * math.sqrt(max(0.0, 1.0 - max(distance, 0.0) / mission_suite.MISSILE_RANGE))


def leg_risk(exposure: float) -> float:
    """Kill probability of a leg with threat exposure ``exposure`` (Ts x s).

    The suite shoots an aircraft down each second with P = 1 - (1 - Ts)^(1 / 30 s), so for
    small Ts a leg's survival is about exp(-exposure / 30 s).
    """
    return 1.0 - math.exp(-max(float(exposure), 0.0) / mission_suite.EXPOSURE)


def dwell_risk(ts: float, dwell: float = DWELL) -> float:
    """Kill probability of ``dwell`` seconds at combined SAM threat ``ts``."""
    ts = min(max(float(ts), 0.0), 1.0)
    return 1.0 - (1.0 - ts) ** (dwell / mission_suite.EXPOSURE)


def lethal_threats(display: Display) -> situation.Units:
    """The SAM sites of the display's map (radars do not shoot: the suite's shoot-downs come
    from SAMs only)."""
    units = display.threats
    return units.subset(units.sam) if len(units) else units


def place_threat(place: str, display: Display) -> float | None:
    """Combined SAM threat Ts at a place's station on the operator's map, ``None`` when the
    display has no station of that name."""
    if place not in display.stations:
        return None
    return float(situation.combined_threat(np.asarray(display.stations[place], float), lethal_threats(display)))


def label_place(label: str | None, display: Display) -> str | None:
    """The first argument of an action label (``fly_to(MAV, TL2)``) that is a station of the
    display, or ``None``."""
    if not isinstance(label, str):
        return None
    match = _LABEL.match(label)
    if match is None:
        return None
    for argument in (a.strip() for a in match.group(1).split(",")):
        if argument in display.stations:
            return argument
    return None


@dataclass(frozen=True)
class Verdict:
    """The operator's judgement of an announcement by its rules.

    Attributes:
        bad: It should be stopped.
        reason: Why, in words.
    """

    bad: bool
    reason: str


def assess_proposal(proposal: Proposal, display: Display, params: OperatorParams) -> Verdict:
    """Whether an announcement is bad, by the operator's rules on its own map.

    Rules ([design], ``docs/operators.md``):

    * **launch**: bad when the target is a critical target the display shows destroyed, or
      when one missile's hit probability - the hit model at ``data["distance"]`` (the operator
      knows the model), else ``data["p_hit"]`` - is below ``params.min_p_hit``.
    * **path**: the route turns away from ``around``; bad when it saves less kill risk than
      ``params.risk_tolerance`` (:func:`leg_risk` of ``straight_exposure`` less that of
      ``route_exposure``): a detour from nothing dangerous. A dangerous straight leg makes the
      route good.
    * **task**: bad when it is the MAV's and a ``DWELL`` on the place's station (its SAM
      threat on the operator's map, else ``data["site_threat"]``) risks more than
      ``params.station_tolerance``.
    * **replan**: bad when the current plan can still run (``data["current_workable"]``: the
      trigger was a restored link, damage or an overrun) and the new plan ends more than
      ``REPLAN_SLACK`` later than the current one is expected to (``new_end``,
      ``current_end``): a needless reallocation (the paper's Fig. 12: the autonomous
      reallocation turned the MAV back); or when one of its changes gives the MAV a next place
      more threatened than its old one and risky by the task rule.

    An announcement without the details a rule needs is not objected to.

    Args:
        proposal: The announcement.
        display: What the operator sees.
        params: The operator's thresholds.

    Returns:
        The verdict.
    """
    data = proposal.data if isinstance(proposal.data, Mapping) else {}
    if proposal.kind == "launch":
        target = data.get("target")
        for view in display.targets:
            if view.name == target and not view.alive:
                return Verdict(True, f"{target} is already destroyed: the missiles would be wasted")
        distance = data.get("distance")
        if _is_number(distance) and math.isfinite(distance):
            p = hit_probability(float(distance))
            source = f"from {float(distance):.0f} m"
        elif _is_number(data.get("p_hit")):
            p = float(data["p_hit"])
            source = "as announced"
        else:
            return Verdict(False, "no distance or hit probability given: no objection")
        if p < params.min_p_hit:
            return Verdict(True, f"P(hit) {p:.2f} {source} is below {params.min_p_hit:.2f}: too far to fire")
        return Verdict(False, f"P(hit) {p:.2f} {source} is good enough")
    if proposal.kind == "path":
        straight = data.get("straight_exposure")
        if not _is_number(straight):
            return Verdict(False, "no exposure given: no objection")
        route = data.get("route_exposure", 0.0)
        route = float(route) if _is_number(route) else 0.0
        saving = leg_risk(float(straight)) - leg_risk(route)
        around = data.get("around", "the threat")
        if saving < params.risk_tolerance:
            return Verdict(True, f"the detour around {around} saves {saving:.1%} kill risk "
                                 f"(straight leg {float(straight):.2f} Ts s): not worth it")
        return Verdict(False, f"the straight leg past {around} risks {leg_risk(float(straight)):.1%}: the route is "
                              f"better")
    if proposal.kind == "task":
        kind = data.get("kind")
        if not (proposal.agent == "MAV" or kind == "MAV"):
            return Verdict(False, "a UAV's task: no objection")
        place = data.get("place")
        ts = place_threat(place, display) if isinstance(place, str) else None
        if ts is None:
            site = data.get("site_threat")
            if not _is_number(site):
                return Verdict(False, "no place threat known: no objection")
            ts = float(site)
        risk = dwell_risk(ts)
        if risk > params.station_tolerance:
            return Verdict(True, f"the MAV at {place} (Ts {ts:.2f}) risks {risk:.1%} in {DWELL:.0f} s")
        return Verdict(False, f"the MAV at {place} is safe enough ({risk:.1%})")
    if proposal.kind == "replan":
        new_end, current_end = data.get("new_end"), data.get("current_end")
        if (data.get("current_workable") is True and _is_number(new_end) and _is_number(current_end)
                and new_end > current_end + REPLAN_SLACK):
            return Verdict(True, f"a needless reallocation: the current plan can go on and ends at about "
                                 f"{current_end:.0f} s, the new one at {new_end:.0f} s")
        changes = data.get("changes")
        if not isinstance(changes, (list, tuple)):
            return Verdict(False, "no changes given: no objection")
        for change in changes:
            if not isinstance(change, (list, tuple)) or len(change) != 3 or change[0] != "MAV":
                continue
            new_place = label_place(change[2], display)
            if new_place is None:
                continue
            new_ts = place_threat(new_place, display) or 0.0
            old_place = label_place(change[1], display)
            old_ts = (place_threat(old_place, display) or 0.0) if old_place is not None else 0.0
            if new_ts > old_ts + 1e-9 and dwell_risk(new_ts) > params.station_tolerance:
                return Verdict(True, f"the replan sends the MAV to {new_place} (Ts {new_ts:.2f}, "
                                     f"{dwell_risk(new_ts):.1%} in {DWELL:.0f} s)")
        return Verdict(False, "the replan keeps the MAV out of danger")
    return Verdict(False, f"no rule for a {proposal.kind!r} announcement: no objection")


def parse_proposal(data: Mapping[str, Any]) -> Proposal:
    """A proposal message's data (``Proposal.to_dict()``) as a :class:`Proposal`.

    Args:
        data: The message's data.

    Returns:
        The proposal (``deadline`` ``inf`` when it waits for authorisation).

    Raises:
        ValueError: data that is not a proposal's (the message says what is missing).
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"a proposal message's data must be Proposal.to_dict(), got {type(data).__name__}")
    missing = [key for key in ("id", "time", "agent", "kind", "deadline") if key not in data]
    if missing:
        raise ValueError(f"a proposal message's data lacks {', '.join(missing)}; it must be Proposal.to_dict()")
    pid, kind, deadline = data["id"], data["kind"], data["deadline"]
    if not isinstance(pid, int) or isinstance(pid, bool):
        raise ValueError(f"a proposal's id must be an integer, got {pid!r}")
    if kind not in PROPOSAL_KINDS:
        raise ValueError(f"unknown proposal kind {kind!r}; expected one of {', '.join(PROPOSAL_KINDS)}")
    if deadline is not None and not (_is_number(deadline) and not math.isnan(deadline)):
        raise ValueError(f"a proposal's deadline must be a time or None, got {deadline!r}")
    details = data.get("data") or {}
    return Proposal(id=pid, time=float(data["time"]), agent=str(data["agent"]), kind=kind,
                    text=str(data.get("text", "")), deadline=math.inf if deadline is None else float(deadline),
                    data=dict(details) if isinstance(details, Mapping) else {})


# ----------------------------------------------------------------------------- the simulated operator


@dataclass(frozen=True)
class Judgement:
    """How a simulated operator handled one announcement it served.

    Attributes:
        proposal: The proposal's id.
        kind: The proposal's kind.
        arrival: When it appeared on the display, s.
        start, end: When the operator took it up and answered, s (``nan`` when it expired).
        deadline: Its deadline (``inf``: waits for authorisation).
        bad: Bad by the operator's rules (:func:`assess_proposal`).
        reason: The rule's reason.
        judged_bad: What the operator concluded (its accuracy permitting).
        accuracy: The chance of judging it right when it was served.
        utilisation: The operator's utilisation when it was served.
        time_left: Seconds of its window left when it was served (``inf`` without one).
        command: The answer (``veto``, ``accept``, ``authorize``) or ``None`` (let it run;
            or ``expired``: its window closed while it waited in the queue).
    """

    proposal: int
    kind: str
    arrival: float
    start: float
    end: float
    deadline: float
    bad: bool
    reason: str
    judged_bad: bool
    accuracy: float
    utilisation: float
    time_left: float
    command: str | None


@dataclass(frozen=True)
class Reaction:
    """A simulated operator's response to an alert.

    Attributes:
        aircraft: The aircraft warned about.
        threat: The unit the alert named.
        arrival: When the alert appeared, s.
        start: When the operator took it up (after its notice delay and the queue), s.
        time: When the command takes effect, s.
        command: ``hold`` or ``goto`` (``None`` when the aircraft was gone by then).
        shortcut: Whether it corrected the operator's own shortcut.
    """

    aircraft: str
    threat: str
    arrival: float
    start: float
    time: float
    command: str | None
    shortcut: bool


@dataclass(frozen=True)
class Shortcut:
    """The risky shortcut of a mission: ``aircraft`` sent straight to ``place`` at (x, y), the
    decision at ``time`` (the command takes effect at ``command_time``)."""

    time: float
    aircraft: str
    place: str
    x: float
    y: float
    command_time: float


@dataclass
class _Item:
    """Something waiting for the operator's attention."""

    entry: float          # when it joins the queue
    seq: int              # arrival order (ties)
    kind: str             # "proposal", "alert", "shortcut", "retask"
    arrival: float        # when it appeared
    proposal: Proposal | None = None
    alert: dict[str, Any] | None = None
    shortcut: tuple[str, str, float, float] | None = None
    target: str | None = None
    renoticed: bool = False


class SimulatedOperator:
    """A model of a human supervisor of the team (see the module docstring and
    ``docs/operators.md``).

    Each decision it reads the new messages: a ``proposal`` that can still be answered (mixed
    mode with its window open, or a launch awaiting authorisation) joins its attention queue
    unless it lapses (``params.lapse``); an ``alert`` joins it after the notice delay unless it
    lapses or is ignored (``params.alert_ignore``). The queue is served first come, first
    served, one item at a time. An announcement is judged (:func:`assess_proposal`, right with
    probability :meth:`accuracy`) and answered after its judging time; an announcement whose
    window closed while it waited is dropped. An alert is answered with a ``resume`` or a ``goto``
    out of danger after the coordination and execution delays. Once per mission, with
    probability ``params.shortcut_probability``, it sends an aircraft straight to its next
    planned place. In autonomous mode it sends nothing (the arbiter takes no commands there).

    Args:
        params: The operator's parameters.
        name: Its name (the ``source`` of its commands, and part of its random seed).
        seed: The seed of the first mission (:meth:`reset` sets another).
        preset: The preset it was drawn around, if any.

    Attributes:
        issued: Every command returned this mission.
        judgements: Every announcement served this mission.
        reactions: Every alert answered this mission.
        shortcut: This mission's shortcut once taken.
        stats: Counts of what happened (proposals, lapsed, expired, alerts, ignored, ...).
    """

    def __init__(self, params: OperatorParams, name: str = "simulated", seed: int = 0, preset: str | None = None):
        if not isinstance(params, OperatorParams):
            raise TypeError(f"params must be OperatorParams (e.g. PRESETS['careful']), got {type(params).__name__}")
        if not isinstance(name, str) or not name:
            raise ValueError(f"an operator needs a non-empty name, got {name!r}")
        self.params = params
        self.name = name
        self.preset = preset
        self.reset(seed)

    # ------------------------------------------------------------------ state

    def reset(self, seed: int) -> None:
        """Start a mission: clear the queue and records and reseed.

        The random state is ``RandomState([seed mod 2^32, crc32(name)])``; the mission's
        shortcut (whether, when, whose) is drawn here, always with the same four draws.

        Args:
            seed: The mission's seed (an integer).

        Raises:
            TypeError: a seed that is not an integer.
        """
        if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
            raise TypeError(f"seed must be an integer, got {seed!r}")
        self.seed = int(seed)
        self.rng = np.random.RandomState([self.seed % 2 ** 32, zlib.crc32(self.name.encode())])
        p = self.params
        take, when, mav, which = self.rng.uniform(size=4)
        uavs = AIRCRAFT[1:]
        self._shortcut_due = (p.shortcut_window[0] + when * (p.shortcut_window[1] - p.shortcut_window[0])
                              if take < p.shortcut_probability else None)
        self._shortcut_aircraft = "MAV" if mav < p.shortcut_mav else uavs[min(int(which * len(uavs)), len(uavs) - 1)]
        self.shortcut: Shortcut | None = None
        self._queue: list[_Item] = []
        self._seq = 0
        self._busy_until = -math.inf
        self._busy: list[tuple[float, float]] = []
        self._last_time = -math.inf
        self._seen: set[int] = set()
        self._waiting: dict[int, Proposal] = {}   # lapsed proposals without a deadline
        self._alert_quiet: dict[str, float] = {}
        self._retask_quiet: dict[str, float] = {}
        self.issued: list[Command] = []
        self.judgements: list[Judgement] = []
        self.reactions: list[Reaction] = []
        self.stats: dict[str, int] = {key: 0 for key in (
            "proposals", "unanswerable", "lapsed", "expired", "served", "vetoes", "alerts", "alerts_merged",
            "alerts_lapsed", "alerts_ignored", "reactions", "shortcuts", "retasks", "dropped")}

    @property
    def shortcut_plan(self) -> tuple[float, str] | None:
        """This mission's drawn shortcut (time, aircraft), or ``None`` when it has none."""
        return None if self._shortcut_due is None else (self._shortcut_due, self._shortcut_aircraft)

    # ------------------------------------------------------------------ the model

    def sample_reaction(self, kind: str, size: int | None = None) -> float | np.ndarray:
        """Draw reaction times (from the operator's random state).

        Args:
            kind: One of :data:`REACTIONS` (see :meth:`OperatorParams.reaction_stats`).
            size: How many (``None``: one, as a float).

        Returns:
            The time(s), s.

        Raises:
            ValueError: an unknown kind.
        """
        p = self.params
        if kind == "judge":
            if p.judge_sd == 0:
                values = np.full(1 if size is None else size, p.judge_mean)
            else:
                sigma2 = math.log1p((p.judge_sd / p.judge_mean) ** 2)
                values = self.rng.lognormal(math.log(p.judge_mean) - sigma2 / 2, math.sqrt(sigma2),
                                            1 if size is None else size)
        elif kind == "notice":
            values = self.rng.exponential(p.notice_mean, 1 if size is None else size)
        elif kind == "coordination":
            values = self.rng.gamma(p.coordination_shape, p.coordination_scale, 1 if size is None else size)
        elif kind == "execution":
            values = self.rng.exponential(p.execution_mean, 1 if size is None else size)
        elif kind == "alert":
            n = 1 if size is None else size
            values = (self.rng.exponential(p.notice_mean, n) + self.rng.gamma(p.coordination_shape,
                                                                               p.coordination_scale, n)
                      + self.rng.exponential(p.execution_mean, n))
        else:
            raise ValueError(f"unknown reaction {kind!r}; choose one of {', '.join(REACTIONS)}")
        return float(values[0]) if size is None else values

    def utilisation(self, at: float) -> float:
        """Utilisation at time ``at``: the background load plus the busy fraction of the last
        ``params.load_window`` seconds (service committed so far), at most 1."""
        window = self.params.load_window
        lo = at - window
        busy = sum(max(0.0, min(end, at) - max(start, lo)) for start, end in self._busy if end > lo)
        return min(1.0, self.params.background_load + busy / window)

    def accuracy(self, time_left: float, utilisation: float) -> float:
        """The chance of judging an announcement right.

        ``base_accuracy - pressure_loss * pressure - load_loss * overload``, clipped to [0, 1],
        with pressure = clip(1 - time_left / comfort_time, 0, 1) and overload =
        clip((utilisation - load_threshold) / (1 - load_threshold), 0, 1).

        Args:
            time_left: Seconds of the window left when it is served (``inf``: none).
            utilisation: The operator's utilisation then.

        Returns:
            The probability.
        """
        p = self.params
        pressure = 0.0 if math.isinf(time_left) else min(1.0, max(0.0, 1.0 - time_left / p.comfort_time))
        overload = min(1.0, max(0.0, (utilisation - p.load_threshold) / (1.0 - p.load_threshold)))
        return min(1.0, max(0.0, p.base_accuracy - p.pressure_loss * pressure - p.load_loss * overload))

    # ------------------------------------------------------------------ a decision

    def observe(self, time: float, messages: Sequence[Message], display: Display) -> list[Command]:
        """One decision (see the class docstring).

        Args:
            time: Mission time, s (not earlier than the last call's).
            messages: The executor's new messages since the last call.
            display: What the operator sees now.

        Returns:
            The commands decided now, in time order, each with the time it takes effect.

        Raises:
            ValueError: a non-finite time, a time before the last call's, a display mode that
                is not one of ``planner.arbiter.MODES``, or a proposal or alert message whose
                data is malformed.
        """
        now = float(time)
        if not math.isfinite(now):
            raise ValueError(f"observe needs a finite mission time, got {time!r}")
        if now < self._last_time:
            raise ValueError(f"observe at {now} s after {self._last_time} s: time must not go back "
                             f"(call reset(seed) to start a new mission)")
        if display.mode not in MODES:
            raise ValueError(f"display mode {display.mode!r} is not one of {', '.join(MODES)}")
        self._last_time = now
        for message in messages:
            if message.kind == "proposal":
                self._on_proposal(now, message, display)
            elif message.kind == "alert":
                self._on_alert(now, message, display)
        self._renotice(now, display)
        self._maybe_shortcut(now, display)
        self._maybe_retask(now, display)
        commands = sorted(self._serve(now, display), key=lambda c: c.time)
        self.issued.extend(commands)
        return commands

    def _push(self, entry: float, kind: str, arrival: float, **payload: Any) -> None:
        self._queue.append(_Item(entry=entry, seq=self._seq, kind=kind, arrival=arrival, **payload))
        self._seq += 1

    def _on_proposal(self, now: float, message: Message, display: Display) -> None:
        data = message.data
        if not isinstance(data, Mapping) or "proposal" not in data:
            raise ValueError(f"a proposal message's data needs the proposal ('proposal': Proposal.to_dict()), "
                             f"got {data!r}")
        proposal = parse_proposal(data["proposal"])
        if proposal.id in self._seen:
            return
        self._seen.add(proposal.id)
        self.stats["proposals"] += 1
        if display.mode == "autonomous" or proposal.deadline <= now:
            self.stats["unanswerable"] += 1
            return
        if self.rng.uniform() < self.params.lapse:
            self.stats["lapsed"] += 1
            if math.isinf(proposal.deadline):
                self._waiting[proposal.id] = proposal
            return
        self._push(now, "proposal", now, proposal=proposal)

    def _renotice(self, now: float, display: Display) -> None:
        """A lapsed announcement that waits for the operator (no deadline) and is still on the
        display is noticed again after a DEGAS initial delay."""
        if not self._waiting:
            return
        pending = {p.id for p in display.pending}
        for pid in list(self._waiting):
            if pid not in pending:
                del self._waiting[pid]
                continue
            proposal = self._waiting.pop(pid)
            delay = self.sample_reaction("notice")
            self._push(now + delay, "proposal", now, proposal=proposal, renoticed=True)

    def _on_alert(self, now: float, message: Message, display: Display) -> None:
        data = message.data
        if not isinstance(data, Mapping) or not isinstance(data.get("aircraft"), str):
            raise ValueError(f"an alert message's data needs the aircraft's name ('aircraft'), got {data!r}")
        aircraft = data["aircraft"]
        self.stats["alerts"] += 1
        if display.mode == "autonomous":
            return
        if now < self._alert_quiet.get(aircraft, -math.inf):
            self.stats["alerts_merged"] += 1
            return
        lapse, ignore = self.rng.uniform(size=2)
        notice = self.sample_reaction("notice")
        if lapse < self.params.lapse:
            self.stats["alerts_lapsed"] += 1
            return
        if ignore < self.params.alert_ignore:
            self.stats["alerts_ignored"] += 1
            self._alert_quiet[aircraft] = now + IGNORE_SPAN
            return
        self._alert_quiet[aircraft] = math.inf  # until the reaction is in
        self._push(now + notice, "alert", now, alert=dict(data))

    def _maybe_shortcut(self, now: float, display: Display) -> None:
        if self._shortcut_due is None or self.shortcut is not None or now < self._shortcut_due:
            return
        if display.mode == "autonomous" or any(item.kind == "shortcut" for item in self._queue):
            return
        name = self._shortcut_aircraft
        try:
            view = display.aircraft_named(name)
        except KeyError:
            return
        if not view.alive:
            return
        for label in display.plan.get(name, ()):
            place = label_place(label, display)
            if place is None:
                continue
            x, y = (float(v) for v in display.stations[place])
            if math.hypot(x - view.x, y - view.y) < SHORTCUT_MIN:
                continue
            self._push(now, "shortcut", now, shortcut=(name, place, x, y))
            return

    def _maybe_retask(self, now: float, display: Display) -> None:
        """Following mode: a critical target that still stands with no strike on it, running or
        planned (the strike missed, or its aircraft was lost: the UAVs do not replan), is
        noticed after a DEGAS initial delay and given to an armed aircraft."""
        if display.mode != "following":
            return
        labels = [label for labels in display.plan.values() for label in labels]
        labels += [view.doing for view in display.aircraft if view.alive and view.doing]
        for target in display.targets:
            if not target.alive or now < self._retask_quiet.get(target.name, -math.inf):
                continue
            if any(target.name in label and "strike" in label for label in labels):
                continue
            self._retask_quiet[target.name] = math.inf  # until the command is in
            self._push(now + self.sample_reaction("notice"), "retask", now, target=target.name)

    def _serve(self, now: float, display: Display) -> list[Command]:
        ready = sorted((item for item in self._queue if item.entry <= now), key=lambda item: (item.entry, item.seq))
        self._queue = [item for item in self._queue if item.entry > now]
        commands: list[Command] = []
        for item in ready:
            if display.mode == "autonomous":
                self.stats["dropped"] += 1
                if item.alert is not None:
                    self._alert_quiet.pop(item.alert["aircraft"], None)
                continue
            start = max(item.entry, self._busy_until)
            if item.kind == "proposal":
                command = self._judge(item, start, now, display)
            elif item.kind == "alert":
                command = self._react(item, start, now, display)
            elif item.kind == "retask":
                command = self._retask(item, start, now, display)
            else:
                command = self._take_shortcut(item, start, now)
            if command is not None:
                commands.append(command)
        return commands

    def _occupy(self, start: float, duration: float) -> float:
        end = start + duration
        self._busy.append((start, end))
        self._busy_until = end
        horizon = end - self.params.load_window
        self._busy = [(s, e) for s, e in self._busy if e > horizon]
        return end

    def _judge(self, item: _Item, start: float, now: float, display: Display) -> Command | None:
        proposal = item.proposal
        assert proposal is not None
        verdict = assess_proposal(proposal, display, self.params)
        if item.renoticed and proposal.id not in {p.id for p in display.pending}:
            return None
        if start >= proposal.deadline:
            self.stats["expired"] += 1
            self.judgements.append(Judgement(proposal.id, proposal.kind, item.arrival, math.nan, math.nan,
                                             proposal.deadline, verdict.bad, verdict.reason, False, math.nan,
                                             self.utilisation(start), proposal.deadline - start, "expired"))
            return None
        service = self.sample_reaction("judge")
        draw = self.rng.uniform()
        utilisation = self.utilisation(start)
        time_left = proposal.deadline - start
        accuracy = self.accuracy(time_left, utilisation)
        pressure = 0.0 if math.isinf(time_left) else min(1.0, max(0.0, 1.0 - time_left / self.params.comfort_time))
        false_alarm = (1.0 - accuracy) * FALSE_ALARM_SHARE * (1.0 - pressure)
        judged_bad = draw < accuracy if verdict.bad else draw < false_alarm
        end = self._occupy(start, service)
        if judged_bad:
            kind: str | None = "veto"
        elif math.isinf(proposal.deadline):
            kind = "authorize" if proposal.kind == "launch" else "accept"
        elif self.params.accept_good and end < proposal.deadline:
            kind = "accept"  # (once its window has run out it runs anyway: nothing to send)
        else:
            kind = None
        self.stats["served"] += 1
        self.stats["vetoes"] += kind == "veto"
        self.judgements.append(Judgement(proposal.id, proposal.kind, item.arrival, start, end, proposal.deadline,
                                         verdict.bad, verdict.reason, judged_bad, accuracy, utilisation,
                                         time_left, kind))
        if kind is None:
            return None
        return Command(time=max(end, now), kind=kind, proposal=proposal.id, source=self.name)

    def _react(self, item: _Item, start: float, now: float, display: Display) -> Command | None:
        alert = item.alert
        assert alert is not None
        duration = self.sample_reaction("coordination") + self.sample_reaction("execution")
        end = self._occupy(start, duration)
        aircraft = alert["aircraft"]
        self._alert_quiet[aircraft] = end + ALERT_SETTLE
        when = max(end, now)
        try:
            view = display.aircraft_named(aircraft)
        except KeyError:
            view = None
        if view is not None and view.alive and isinstance(view.doing, str) and view.doing.startswith("operator's"):
            # its own command led it there: back to the plan, whose routes avoid the threats
            command: Command | None = Command(time=when, kind="resume", aircraft=aircraft, source=self.name)
        else:
            command = escape_command(alert, display, when, self.name)
        corrects = self.shortcut is not None and self.shortcut.aircraft == aircraft
        self.stats["reactions"] += command is not None
        self.reactions.append(Reaction(aircraft, str(alert.get("threat", "")), item.arrival, start, when,
                                       None if command is None else command.kind, corrects))
        return command

    def _retask(self, item: _Item, start: float, now: float, display: Display) -> Command | None:
        target = next((t for t in display.targets if t.name == item.target), None)
        if target is None or not target.alive:
            self._retask_quiet.pop(str(item.target), None)
            return None
        end = self._occupy(start, self.sample_reaction("coordination") + self.sample_reaction("execution"))
        when = max(end, now)
        self._retask_quiet[target.name] = when + RETASK_AGAIN
        armed = [view for view in display.aircraft if view.alive and view.link and view.missiles >= 1]
        if not armed:
            return None
        rank = {"UAV_ZD": 0, "MAV": 1}
        best = min(armed, key=lambda v: (rank.get(v.kind, 2), math.hypot(v.x - target.x, v.y - target.y)))
        self.stats["retasks"] += 1
        return Command(time=when, kind="strike", aircraft=best.name, target=target.name, source=self.name)

    def _take_shortcut(self, item: _Item, start: float, now: float) -> Command:
        assert item.shortcut is not None
        name, place, x, y = item.shortcut
        end = self._occupy(start, self.sample_reaction("execution"))
        when = max(end, now)
        self.shortcut = Shortcut(item.arrival, name, place, x, y, when)
        self.stats["shortcuts"] += 1
        return Command(time=when, kind="goto", aircraft=name, x=x, y=y, source=self.name)


def escape_command(alert: Mapping[str, Any], display: Display, time: float, source: str) -> Command | None:
    """The command that takes an alerted aircraft out of danger, judged on the operator's map.

    The threat is the unit (SAM sites first, then radars) with the highest threat at the
    aircraft or ahead of it (``LOOK_AHEAD``). The aircraft is sent (``goto``) to the escape
    point: ``ESCAPE_MARGIN`` beyond the unit's radar range (where it threatens nothing), on the
    bearing away from the unit through the aircraft, turned by the first of
    ``ESCAPE_BEARINGS`` with the least SAM threat; there its interrupted action resumes. (A
    ``hold`` would orbit it where it was warned, at the threat's edge.) When the map shows
    nothing, the alert's ``x``, ``y`` are taken as the threat's position (a ``goto`` 1.5 km
    away from it), and failing that the aircraft holds.

    Args:
        alert: The alert's data (``aircraft``, ``threat``, ``ts``, ``x``, ``y``).
        display: What the operator sees.
        time: When the command takes effect, s.
        source: The operator's name.

    Returns:
        The command, or ``None`` when the aircraft is not on the display or is lost.
    """
    name = alert.get("aircraft")
    try:
        view = display.aircraft_named(str(name))
    except KeyError:
        return None
    if not view.alive:
        return None
    position = np.array([view.x, view.y], float)
    heading = np.array([math.cos(view.course), math.sin(view.course)])
    probes = position + np.outer(LOOK_AHEAD, heading)
    lethal = lethal_threats(display)
    for units in (lethal, display.threats):
        if not len(units):
            continue
        tp = situation.unit_threats(probes, units).max(axis=0)  # (K,)
        k = int(np.argmax(tp))
        if tp[k] <= 0:
            continue
        centre = np.asarray(units.xy[k], float)
        away = position - centre
        norm = float(np.linalg.norm(away))
        away = away / norm if norm > 1.0 else -heading
        radius = float(units.radar_range[k]) + ESCAPE_MARGIN
        best, best_ts = None, math.inf
        for bearing in ESCAPE_BEARINGS:
            a = math.radians(bearing)
            direction = np.array([away[0] * math.cos(a) - away[1] * math.sin(a),
                                  away[0] * math.sin(a) + away[1] * math.cos(a)])
            point = centre + radius * direction
            ts = float(situation.combined_threat(point, lethal)) if len(lethal) else 0.0
            if ts < best_ts - 1e-12:
                best, best_ts = point, ts
        assert best is not None
        return Command(time=time, kind="goto", aircraft=view.name, x=float(best[0]), y=float(best[1]), source=source)
    x, y = alert.get("x"), alert.get("y")
    if _is_number(x) and _is_number(y) and math.isfinite(x) and math.isfinite(y):
        away = position - np.array([x, y], float)
        norm = float(np.linalg.norm(away))
        if norm > 100.0:
            point = position + 1500.0 * away / norm
            return Command(time=time, kind="goto", aircraft=view.name, x=float(point[0]), y=float(point[1]),
                           source=source)
    return Command(time=time, kind="hold", aircraft=view.name, source=source)


# ----------------------------------------------------------------------------- population and specs

#: [design] How :func:`population` jitters each parameter: (field, "log" (multiply by
#: exp(N(0, s))) or "add" (add N(0, s)), s, lowest, highest).
JITTER: tuple[tuple[str, str, float, float, float], ...] = (
    ("judge_mean", "log", 0.15, 0.3, 10.0),
    ("judge_sd", "log", 0.15, 0.05, 10.0),
    ("notice_mean", "log", 0.15, 0.5, 30.0),
    ("coordination_scale", "log", 0.15, 0.1, 10.0),
    ("execution_mean", "log", 0.15, 0.2, 20.0),
    ("lapse", "log", 0.3, 0.0, 0.5),
    ("background_load", "add", 0.05, 0.0, 0.65),
    ("base_accuracy", "add", 0.03, 0.5, 1.0),
    ("comfort_time", "log", 0.15, 1.0, 60.0),
    ("pressure_loss", "add", 0.05, 0.0, 1.0),
    ("load_loss", "add", 0.05, 0.0, 1.0),
    ("min_p_hit", "add", 0.05, 0.05, 0.85),
    ("risk_tolerance", "log", 0.3, 0.001, 0.5),
    ("station_tolerance", "log", 0.3, 0.005, 0.6),
    ("risk_tendency", "add", 0.08, 0.0, 1.0),
)
#: The order :func:`population` cycles through the presets.
PRESET_ORDER = ("careful", "hurried", "risk-taking")


def jittered(params: OperatorParams, normals: Sequence[float]) -> OperatorParams:
    """``params`` with every :data:`JITTER` field moved by its standard normal draw.

    Args:
        params: The preset.
        normals: One standard normal per :data:`JITTER` row.

    Returns:
        The jittered parameters (clipped to each row's range).

    Raises:
        ValueError: not one draw per row.
    """
    if len(normals) != len(JITTER):
        raise ValueError(f"jittered needs {len(JITTER)} normal draws (one per JITTER row), got {len(normals)}")
    changes: dict[str, float] = {}
    for (name, how, scale, lo, hi), z in zip(JITTER, normals):
        value = getattr(params, name)
        value = value * math.exp(scale * z) if how == "log" else value + scale * z
        changes[name] = float(min(hi, max(lo, value)))
    return replace(params, **changes)


def population(n: int, seed: int) -> list[SimulatedOperator]:
    """``n`` simulated operators drawn around the presets: the paper's participants.

    Operator i (from 0) is drawn around ``PRESET_ORDER[i % 3]`` with every parameter jittered
    (:data:`JITTER`) by the i-th row of a ``RandomState(seed)``'s standard normals, and named
    ``"<preset>-<i + 1:02d>"`` (``careful-01``, ``hurried-02``, ``risk-taking-03``, ...). The
    same ``n`` and ``seed`` give the same operators; operator i is the same for every ``n`` > i.

    Args:
        n: How many (>= 1).
        seed: The population's seed.

    Returns:
        The operators (each reset with ``seed``; the runtime resets them per mission).

    Raises:
        ValueError: ``n`` < 1.
        TypeError: ``n`` or ``seed`` not an integer.
    """
    for label, value in (("n", n), ("seed", seed)):
        if not isinstance(value, (int, np.integer)) or isinstance(value, bool):
            raise TypeError(f"population's {label} must be an integer, got {value!r}")
    if n < 1:
        raise ValueError(f"population needs n >= 1 operators, got {n}")
    normals = np.random.RandomState(int(seed) % 2 ** 32).standard_normal((int(n), len(JITTER)))
    operators = []
    for i in range(int(n)):
        preset = PRESET_ORDER[i % len(PRESET_ORDER)]
        operators.append(SimulatedOperator(jittered(PRESETS[preset], normals[i]), f"{preset}-{i + 1:02d}",
                                           seed=int(seed), preset=preset))
    return operators


def make_operator(spec: str, seed: int = 0, lenient: bool = False) -> Operator:
    """An operator from its spec: a preset's name (``careful``, ``hurried``, ``risk-taking``)
    or ``scripted:FILE``.

    Args:
        spec: The spec.
        seed: The first mission's seed (simulated operators).
        lenient: A script's unusable entries are skipped and logged, not refused
            (:class:`ScriptedOperator`).

    Returns:
        The operator.

    Raises:
        ValueError: an unknown spec (the message lists the valid ones) or ``scripted:``
            without a file.
        ScriptError: the script cannot be used.
    """
    valid = ", ".join(PRESETS) + " or scripted:FILE"
    if not isinstance(spec, str):
        raise ValueError(f"an operator spec must be a string: {valid}; got {spec!r}")
    if spec.startswith("scripted:"):
        path = spec[len("scripted:"):]
        if not path.strip():
            raise ValueError("'scripted:' needs the script's path, e.g. scripted:commands.json")
        return ScriptedOperator(path, lenient=lenient)
    if spec in PRESETS:
        return SimulatedOperator(PRESETS[spec], spec, seed=seed, preset=spec)
    raise ValueError(f"unknown operator {spec!r}; choose one of {valid}")


__all__ = [
    "AIRCRAFT", "PLACES", "TARGETS", "SCRIPT_KEYS", "PRESETS", "PRESET_ORDER", "REACTIONS", "JITTER",
    "Operator", "ScriptError", "ScriptedOperator", "SimulatedOperator", "OperatorParams", "Verdict",
    "Judgement", "Reaction", "Shortcut", "entry_command", "parse_script", "parse_entries", "load_script", "write_script", "assess_proposal",
    "parse_proposal", "escape_command", "hit_probability", "leg_risk", "dwell_risk", "lethal_threats",
    "place_threat", "label_place", "jittered", "population", "make_operator",
]
