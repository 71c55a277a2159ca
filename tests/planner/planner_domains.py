"""Small hand-made domains with known optimal plans, shared by the planner tests."""

from __future__ import annotations

from planner.lang import (
    Action,
    Assign,
    Check,
    Domain,
    Eq,
    ForEach,
    Method,
    Ne,
    Subtask,
    Task,
    dynamic,
    static,
)
from planner.problem import Problem


def delivery_domain() -> Domain:
    """Robots move along a line and deliver parcels; moving costs the distance."""
    d = Domain("delivery")
    d.entity_type("Place", x=static("number"))
    d.entity_type("Robot", agent=True, at=dynamic("Place"), speed=static("number"))
    d.entity_type("Parcel", at=dynamic("Place"), dest=static("Place"), carrier=dynamic("Robot", default=None))

    def distance(view, binding):
        return abs(view.get(binding["frm"], "x") - view.get(binding["to"], "x"))

    d.add(
        Task("All", {}),
        Task("Deliver", {"p": "Parcel"}),
        Task("Goto", {"r": "Robot", "to": "Place"}),
        Action(
            "move", {"r": "Robot", "frm": "Place", "to": "Place"}, agents=("r",),
            preconditions=[Eq("?r.at", "?frm"), Ne("?frm", "?to")],
            effects=[Assign("?r.at", "?to")],
            cost=distance,
            duration=lambda view, binding: distance(view, binding) / view.get(binding["r"], "speed"),
        ),
        Action(
            "pick", {"r": "Robot", "p": "Parcel"}, agents=("r",),
            preconditions=[Eq("?r.at", "?p.at"), Eq("?p.carrier", None)],
            effects=[Assign("?p.carrier", "?r")], cost=1, duration=1,
        ),
        Action(
            "drop", {"r": "Robot", "p": "Parcel"}, agents=("r",),
            preconditions=[Eq("?p.carrier", "?r")],
            effects=[Assign("?p.carrier", None), Assign("?p.at", "?r.at")], cost=1, duration=1,
        ),
        Method("GotoThere", "Goto", goal=[Eq("?r.at", "?to")], variables={"frm": "Place"},
               preconditions=[Eq("?r.at", "?frm")], subtasks=[Subtask(1, "move", "?r", "?frm", "?to")]),
        Method(
            "DeliverBy", "Deliver", goal=[Eq("?p.at", "?p.dest")], variables={"r": "Robot"}, ordered=True,
            subtasks=[Subtask(1, "Goto", "?r", "?p.at"), Subtask(2, "pick", "?r", "?p"),
                      Subtask(3, "Goto", "?r", "?p.dest"), Subtask(4, "drop", "?r", "?p")],
        ),
        Method("AllParcels", "All", subtasks=[ForEach(1, "p", "Parcel", "Deliver", ("?p",))]),
    )
    return d


def delivery_problem() -> Problem:
    """r1 (fast) at A with p1 for B; r2 (slow) at C with p2 for B. Optimum: each robot delivers
    its own parcel, cost 24, both working in parallel from time 0."""
    problem = Problem(delivery_domain(), "delivery")
    for name, x in (("A", 0), ("B", 10), ("C", 20)):
        problem.add(name, "Place", x=x)
    problem.add("r1", "Robot", at="A", speed=2)
    problem.add("r2", "Robot", at="C", speed=1)
    problem.add("p1", "Parcel", at="A", dest="B")
    problem.add("p2", "Parcel", at="C", dest="B")
    problem.set_task("All")
    return problem


def workshop_domain() -> Domain:
    """Workers make parts; a part may need another part first; workers have rates and speeds."""
    d = Domain("workshop")
    d.entity_type("Worker", agent=True, rate=static("number"), slowness=static("number", default=1.0))
    d.entity_type("Part", done=dynamic("bool", default=False), needs=static("Part", default=None),
                  effort=static("number", default=1.0))

    def needs_done(view, binding):
        needed = view.get(binding["p"], "needs")
        return needed is None or view.get(needed, "done")

    d.add(
        Task("MakeAll", {}),
        Task("Make", {"p": "Part"}),
        Action(
            "make", {"w": "Worker", "p": "Part"}, agents=("w",),
            preconditions=[Eq("?p.done", False), Check("parts {p} needs are done", needs_done, uses=("p",))],
            effects=[Assign("?p.done", True)],
            cost=lambda view, b: view.get(b["w"], "rate") * view.get(b["p"], "effort"),
            duration=lambda view, b: view.get(b["w"], "slowness") * view.get(b["p"], "effort"),
        ),
        Method("ByWorker", "Make", goal=[Eq("?p.done", True)], variables={"w": "Worker"},
               subtasks=[Subtask(1, "make", "?w", "?p")]),
        Method("Sequentially", "MakeAll", subtasks=[ForEach(1, "p", "Part", "Make", ("?p",), sequential=True)]),
    )
    return d


def workshop_problem(parts: list[tuple[str, dict]], workers: list[tuple[str, dict]]) -> Problem:
    """A workshop problem.

    Args:
        parts: ``(name, attributes)`` per part, in order.
        workers: ``(name, attributes)`` per worker.
    """
    problem = Problem(workshop_domain(), "workshop")
    for name, values in workers:
        problem.add(name, "Worker", **values)
    for name, values in parts:
        problem.add(name, "Part", **values)
    problem.set_task("MakeAll")
    return problem
