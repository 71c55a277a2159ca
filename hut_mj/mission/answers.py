"""The team's answers on the physics (mixed mode, ``MissionConfig.evaluate``): an operator's
command projected and accepted, warned against or countered, a reallocation completed by the
planner and projected against the plan, the team's own proposals projected against their
alternative (``hut_mj.mission.whatif``; the candidates and the words are
``hut_mj.mission.evaluation``'s).

Parts of one ``hut_mj.mission.executor.MissionRun`` decision: each function takes the run
(``run``) whose decision it serves, and uses its replanner, evaluator, bridge and log.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hut_mj.mission import evaluation
from hut_mj.mission.messages import Evaluation
from hut_mj.mission.planning import PlanRecord
from hut_mj.suite.mission_view import MissionView
from planner.arbiter import OPD, REALLOCATING, Command, advise
from planner.hut import build_problem


@dataclass(frozen=True)
class Advice:
    """An operator's command the team advised against, held until the operator answers: the
    advice runs (the command is dropped, or the team's ``alternative`` taken instead) unless the
    operator insists.

    Attributes:
        command: The command held.
        verdict: ``warn`` or ``counter``.
        alternative: The counter-proposal's candidate (``routed`` or ``completion``), if any.
        record: The completion's plan (a ``completion`` counter-proposal).
    """

    command: Command
    verdict: str
    alternative: str | None = None
    record: Any = None



def completion(run, command: Command, view: MissionView) -> tuple[PlanRecord | None, str | None]:
    """The planner's completion of a reallocation (``planner.sketch``), or why there is none."""
    try:
        sketch = evaluation.sketch_of(command, run.current, run.layout.aircraft)
    except ValueError as why:
        return None, str(why)
    world = run.replanner.world(view, run.time, run.knowledge, run.names, set(run.overrides), run.withdrawn)
    problems = evaluation.ruled_out(sketch, build_problem(world))
    if problems:
        return None, "; ".join(problems)
    record = run.replanner.plan(view, run.time, f"the {command.source}'s {command.kind}: {sketch.describe()}",
                                 run.knowledge, run.names, set(run.overrides), run.withdrawn, sketch=sketch)
    if record.result is None:
        return None, (record.error or "no plan keeps it").splitlines()[0]
    return record, None


def evaluate_command(run, command: Command, view: MissionView) -> bool:
    """Project an operator's command (``hut_mj.mission.evaluation``) and answer it: accept
    (returns False: the caller carries it out), or reject it, or hold it behind the team's
    advice (returns True). A reallocation is projected as its completion against the plan."""
    sketch = None if command.kind in REALLOCATING else evaluation.sketch_of(command)
    record, reason = None, None
    if command.kind in REALLOCATING:
        record, reason = completion(run, command, view)
    elif sketch is not None:
        world = run.replanner.world(view, run.time, run.knowledge, run.names, set(run.overrides),
                                     run.withdrawn)
        problems = evaluation.ruled_out(sketch, build_problem(world))
        reason = "; ".join(problems) if problems else None
        if reason is None:
            record = run.replanner.plan(view, run.time, f"the operator's {command.kind} of {command.aircraft}",
                                         run.knowledge, run.names, set(run.overrides), run.withdrawn,
                                         sketch=sketch)
    if reason is not None:
        reason = f"the {command.source}'s {command.kind} of {command.aircraft} cannot be done: {reason}"
        run._say("team", "evaluation", reason,
                  payload=Evaluation("command", command.to_dict(), "reject", reason, None, OPD["evaluation"]),
                  subject="command", about=command.to_dict(), verdict="reject", reason=reason)
        run._say(command.source, "command", f"{command.kind} from the {command.source}: rejected ({reason})",
                  command=command.to_dict(), outcome="rejected")
        return True
    candidates = [("without", evaluation.drop(command)), ("command", evaluation.keep)]
    alternative = None
    if command.kind in REALLOCATING:
        candidates[1] = ("command", evaluation.completion(command, record))
    elif command.kind == "goto":
        alternative = "routed"
        candidates.append((alternative, evaluation.routed(command)))
    elif record is not None and record.result is not None:
        alternative = "completion"
        candidates.append((alternative, evaluation.completion(command, record)))
    projection = run.evaluator.project(run._snapshot, view, run.time, candidates)
    difference = projection.paired("command", "without")
    better = None if alternative is None else projection.paired(alternative, "command")
    verdict = advise(difference, better)
    reason = evaluation.command_reason(verdict, command, projection, alternative)
    run._say("team", "evaluation", reason,
              payload=Evaluation("command", command.to_dict(), verdict, reason, projection, OPD["evaluation"]),
              subject="command", about=command.to_dict(), verdict=verdict, reason=reason,
              projection=projection.to_dict(), wall_seconds=projection.wall_seconds)
    if verdict == "accept":
        if command.kind in REALLOCATING:
            run._carry_out(command, view, record)
            return True  # carried out here, with the completion projected
        return False
    text = (f"counter-proposal to {command.source}'s {command.kind} of {command.aircraft}: "
            + ("fly it around the known threats" if alternative == "routed" else "the team's plan that keeps it")
            if verdict == "counter" else f"warning: {reason}")
    kept = record if command.kind in REALLOCATING or (verdict == "counter" and alternative == "completion") else None
    run.bridge.propose(run.time, "team", "advice", text,
                        {"command": command.to_dict(), "verdict": verdict, "alternative": alternative,
                         "figures": {k: f.to_dict() for k, f in projection.figures.items()}},
                        Advice(command, verdict, alternative if verdict == "counter" else None, kept))
    return True

def advised(run, advice: Advice, decision) -> None:
    """The operator's answer to the team's advice: insist (the command runs), or the advice
    runs (the command dropped, or the team's alternative taken)."""
    command, view = advice.command, run._view
    if decision.outcome == "vetoed":
        run._carry_out(command, view, advice.record if command.kind in REALLOCATING else None)
    elif advice.alternative == "routed":
        run._route.add(id(command))
        run._carry_out(command, view)
    elif advice.alternative == "completion":
        run._adopt(advice.record)
    else:
        run._say(command.aircraft, "finish", f"{command.aircraft} does not fly the operator's {command.kind}: "
                  "the team's advice stands", payload=command, command=command.to_dict())

def evaluate_proposals(run, view: MissionView) -> None:
    """The team's own proposals of this decision, projected against their alternative."""
    for proposal in run._announced:
        if proposal.kind not in run.config.evaluate or proposal.kind == "advice":
            continue
        projection = run.evaluator.project(run._snapshot, view, run.time,
                                            [("vetoed", evaluation.forced(proposal.id, "vetoed")),
                                             ("runs", evaluation.forced(proposal.id, "run"))])
        reason = evaluation.proposal_reason(proposal, projection)
        run._say("team", "evaluation", reason,
                  payload=Evaluation(proposal.kind, proposal.id, None, reason, projection, OPD["evaluation"]),
                  subject=proposal.kind, about=proposal.id, verdict=None, reason=reason,
                  projection=projection.to_dict(), wall_seconds=projection.wall_seconds)

