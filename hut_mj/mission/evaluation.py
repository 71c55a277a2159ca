"""The team's evaluation of decisions on the physics (mixed mode): the candidates a decision
is projected with (``hut_mj.mission.whatif``), and what the projection says in words.

An operator's command that directs an aircraft is projected three ways from the start of the
decision that takes it up: ``without`` it, with the ``command`` as given, and with the team's
alternative where it has one: for a ``goto``, the same point flown around the known threats
(``routed``); for a ``strike`` or a ``search``, the planner's completion of the human's choice
(``completion``: a replan that keeps the choice fixed, ``planner.sketch``). A command the HUT
domain rules out (an aircraft without the capability, a lost one) is rejected with the
domain's explanation before anything is projected. The team's answer
(``planner.arbiter.advise``): accept the command when it projects no worse, warn when it
projects worse (naming the risk and its numbers), counter-propose the alternative when that
projects clearly better; a warning or a counter-proposal holds the command for the operator,
who may insist.

The team's own proposals are projected ``vetoed`` (the alternative: hold the task, hold fire,
fly straight, keep the current plan) against ``runs``; the figures go with the announcement.
"""

from __future__ import annotations

from hut_mj.mission.world import TEAM
from planner.arbiter import OPD
from planner.sketch import AssessWith, Assign, IdentifyWith, Sketch, StrikeWith
from planner.sketch import check as check_sketch

#: What an ``assign`` of a target with each role fixes.
_ROLE = {"strike": StrikeWith, "identify": IdentifyWith, "assess": AssessWith}
_SEARCHES = ("search", "search_escorted")


def sketch_of(command, runs=(), team=TEAM) -> Sketch | None:
    """The human's choice a command makes, as a plan sketch: a ``strike`` or ``search`` (the
    aircraft does that work), an ``assign`` (the task location's search, or the target's work
    in its role, goes to the aircraft or formation), a ``swap`` (each of the two takes the task
    locations the other has still to search in the current plan, ``runs``); ``None`` for a
    command that makes no choice of who does what. ``team``: (name, airframe, formation) per
    aircraft (a layout's ``aircraft``; default the seeded team), whose formations a swap names.

    Raises:
        ValueError: a swap of two that have nothing left to search (the message says so).
    """
    if command.kind == "strike":
        return Sketch((StrikeWith(command.target, command.aircraft),))
    if command.kind == "search":
        return Sketch((Assign(command.place, command.aircraft),))
    if command.kind == "assign":
        if command.place is not None:
            return Sketch((Assign(command.place, command.aircraft),))
        return Sketch((_ROLE[command.role](command.target, command.aircraft),))
    if command.kind == "swap":
        mine, theirs = _searches_of(command.aircraft, runs, team), _searches_of(command.other, runs, team)
        if not mine and not theirs:
            raise ValueError(f"neither {command.aircraft} nor {command.other} has a task location still to "
                             "search in the plan")
        return Sketch(tuple(Assign(place, command.other) for place in mine)
                      + tuple(Assign(place, command.aircraft) for place in theirs))
    return None


def _searches_of(agent: str, runs, team=TEAM) -> list[str]:
    """The task locations ``agent`` (an aircraft, or a formation: its members) has still to
    search in the plan's ``runs``."""
    out = []
    for run in runs:
        action = run.action
        if run.status in ("pending", "running") and action.name in _SEARCHES:
            place = action.args[-1]
            members = action.args[:-1]
            if (agent in members or agent == _formation_of(members, team)) and place not in out:
                out.append(place)
    return out


def _formation_of(members, team=TEAM) -> str | None:
    formations = {formation for name, _, formation in team if name in members}
    return formations.pop() if len(formations) == 1 else None


FATAL = ("no capability", "is lost", "no aircraft", "no target", "no task location")


def ruled_out(sketch: Sketch, problem) -> list[str]:
    """What the domain rules out of a command's choice whatever the plan (a capability the
    interdependence table does not give, an aircraft lost, a name that does not exist), with
    every other problem the domain finds in it (a failed precondition, with its values);
    empty when nothing rules it out (a precondition the plan may still meet is no reason)."""
    problems = check_sketch(sketch, problem)
    return problems if any(word in p for p in problems for word in FATAL) else []


def drop(command):
    """The candidate without ``command``: a fork's queue loses it."""
    def change(run) -> None:
        run.commands = [c for c in run.commands if c is not command]
    return change


def keep(run) -> None:
    """The candidate as the mission goes on (nothing changed)."""


def routed(command):
    """The candidate with ``command`` (a goto) flown around the known threats."""
    def change(run) -> None:
        run._route.add(id(command))
    return change


def completion(command, record):
    """The candidate with the planner's completion of ``command`` adopted instead of it."""
    def change(run) -> None:
        run.commands = [c for c in run.commands if c is not command]
        run._adopt(record)
    return change


def forced(proposal: int, outcome: str):
    """The candidate in which proposal ``proposal`` (still to be made) ``runs`` or is
    ``vetoed``."""
    def change(run) -> None:
        run.arbiter.force(proposal, outcome)
    return change


def risk_text(projection, a: str, b: str) -> str:
    """The risks of candidate ``a`` against ``b``, in words, with their numbers."""
    fa, fb = projection.figures[a], projection.figures[b]
    within = f"within {projection.horizon:g} s"
    parts = [f"P(MAV lost) {fa.mav_lost:.2f} against {fb.mav_lost:.2f}"]
    worst = max(fa.lost, key=lambda name: fa.lost[name] - fb.lost.get(name, 0.0))
    if worst != "MAV" and fa.lost[worst] > fb.lost[worst]:
        parts.append(f"P({worst} lost) {fa.lost[worst]:.2f} against {fb.lost[worst]:.2f}")
    parts.append(f"exposure {fa.exposure[0]:.1f} against {fb.exposure[0]:.1f} Ts s")
    paired = projection.paired(a, b)
    se = paired["se"]
    parts.append(f"return {paired['mean']:+.1f}" + ("" if se != se else f" +- {se:.1f}"))
    return f"{', '.join(parts)} {within} ({projection.rollouts} rollouts)"


def command_reason(verdict: str, command, projection, alternative: str | None) -> str:
    """The team's answer to a command, in words."""
    what = f"the operator's {command.kind} of {command.aircraft}"
    if verdict == "counter":
        better = "flying it around the known threats" if alternative == "routed" else "the team's plan that keeps it"
        gain = projection.paired(alternative, "command")
        se = "" if gain["se"] != gain["se"] else f" +- {gain['se']:.1f}"
        return (f"{what}: {better} projects better by {gain['mean']:+.1f}{se} in return; the command as given: "
                f"{risk_text(projection, 'command', alternative)} (against {better})")
    if verdict == "warn":
        return f"{what} projects worse than leaving it out: {risk_text(projection, 'command', 'without')}"
    return f"{what} projects no worse than leaving it out: {risk_text(projection, 'command', 'without')}"


def proposal_reason(proposal, projection) -> str:
    """A proposal's projected figures against its alternative, in words."""
    return (f"proposal {proposal.id} ({proposal.text}) runs: {risk_text(projection, 'runs', 'vetoed')} "
            f"(against vetoed)")


__all__ = ["OPD", "sketch_of", "ruled_out", "drop", "keep", "routed", "completion", "forced", "risk_text",
           "command_reason", "proposal_reason"]
