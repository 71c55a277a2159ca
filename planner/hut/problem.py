"""The HUT planning problem of a :class:`~planner.hut.world.HUTWorld`, and its social rules."""

from __future__ import annotations

from planner.hut.domain import build_domain
from planner.hut.ia_table import hut_ia_table
from planner.hut.world import HUTWorld
from planner.ia import IATable
from planner.lang import Domain
from planner.problem import Problem
from planner.social import Makespan, SocialRules, UndesirableSequence

#: [design] Weight of the makespan, per second: one cost unit per minute of mission, about what
#: an aircraft's search at a lightly defended place costs. It makes the team work in parallel
#: (a second formation saves minutes for a few tenths of fuel and exposure).
MAKESPAN_WEIGHT = 1.0 / 60.0
#: [design] Weight of the mission time, per second: the time the last strike ends (the suite's
#: mission is accomplished when both targets fall), one cost unit per minute, so targets are
#: struck early rather than after the other task locations are searched.
MISSION_TIME_WEIGHT = 1.0 / 60.0


def build_problem(world: HUTWorld, ia_table: IATable | None = None, domain: Domain | None = None) -> Problem:
    """The HUT problem of a mission state.

    Args:
        world: What the planner knows of the mission now.
        ia_table: IA table (default :func:`~planner.hut.ia_table.hut_ia_table`).
        domain: Domain to use (default :func:`~planner.hut.domain.build_domain`).

    Returns:
        The problem, with ``WholeMission`` as top task, the IA table attached and the
        formations (and extra MAVs) declared interchangeable. Plan times count from
        ``world.time``.
    """
    problem = Problem(domain or build_domain(), name=world.name)
    for place in world.places:
        problem.add(place.name, "Location", x=place.x, y=place.y, area=place.area,
                    searched=place.searched, defended=place.defended)
    for target in world.targets:
        problem.add(target.name, "Target", location=target.place, missiles_needed=target.missiles_needed,
                    detected=target.identified or _place(world, target.place).searched,
                    identified=target.identified, destroyed=target.destroyed, assessed=target.assessed,
                    attack=target.attack)
        for aircraft in sorted(target.suppressors):
            problem.insert(target.name, "suppressors", aircraft)
        problem.insert(target.place, "targets", target.name)
    formations: dict[str, list[str]] = {}
    for a in world.aircraft:
        kind = world.kinds[a.kind]
        problem.add(
            a.name, "Aircraft", kind=a.kind, speed=a.speed, fuel_per_km=kind.fuel_per_km,
            risk_weight=kind.risk_weight, sensors=kind.sensors, position=a.position, missiles=a.missiles,
            status="lost" if a.lost else "ok", comm_ok=a.comm_ok, airborne=a.airborne and not a.lost,
        )
        if a.formation is not None:
            formations.setdefault(a.formation, []).append(a.name)
    for formation, members in formations.items():
        scout, escort = members
        problem.add(formation, "Formation", scout=scout, escort=escort, members=members)
        for member in members:
            problem.set(member, "formation", formation)
    commander = next(a.name for a in world.aircraft if a.kind == "MAV")
    problem.add(
        "Mission", "Mission", commander=commander, base=world.places[0].name,
        locations=[p.name for p in world.task_locations], targets=[t.name for t in world.targets],
        tables=world.tables, costs=world.costs, times=world.times, kinds=tuple(world.kinds.values()),
        planned=world.planned,
    )
    problem.set_task("WholeMission")
    problem.ia_table = ia_table if ia_table is not None else hut_ia_table()
    if len(formations) >= 2:  # a team of one formation has nothing to swap it with
        problem.declare_interchangeable([(f, members[0], members[1]) for f, members in formations.items()])
    extra_mavs = [(a.name,) for a in world.aircraft if a.kind == "MAV" and a.name != commander]
    if len(extra_mavs) >= 2:
        problem.declare_interchangeable(extra_mavs)
    return problem


def _place(world: HUTWorld, name: str):
    """The place of ``world`` called ``name``."""
    return next(p for p in world.places if p.name == name)


def hut_social_rules() -> SocialRules:
    """The social rules of the HUT domain (weights are [design] choices, per second).

    Returns:
        Wasted time 0.2 per minute waited, effort balance 2.0 per standard deviation of actions,
        intricacy 0.5 per cross-stream link, makespan :data:`MAKESPAN_WEIGHT` per second, the
        mission time (``mission_time``: the end of the last strike) :data:`MISSION_TIME_WEIGHT`
        per second, and the undesirable sequence ``fly_to`` then ``fly_to`` (an aircraft passing
        through a place without working there), 1.0 each.
    """
    return SocialRules(
        wasted_time=0.2 / 60.0,
        effort_balance=2.0,
        intricacy=0.5,
        makespan=MAKESPAN_WEIGHT,
        undesirable=[UndesirableSequence(("fly_to", "fly_to"), weight=1.0)],
        extra=[Makespan(MISSION_TIME_WEIGHT, names=("strike",), name="mission_time")],
    )
