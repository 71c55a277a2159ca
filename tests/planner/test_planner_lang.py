"""The domain language: attributes, terms, conditions, effects, ordering, and domain errors."""

from __future__ import annotations

import pytest

from planner.errors import (
    ArityError,
    AttributeKindError,
    CyclicOrderingError,
    StaticAttributeWriteError,
    UndefinedAttributeError,
    UndefinedEntityError,
    UndefinedParameterError,
    UndefinedTaskError,
    UndefinedTypeError,
    UninitialisedAttributeError,
)
from planner.lang import (
    Action,
    AnyOf,
    Assign,
    Attr,
    CompileContext,
    Domain,
    Eq,
    ForEach,
    In,
    Insert,
    Method,
    Not,
    NotIn,
    Remove,
    Subtask,
    Task,
    Update,
    dynamic,
    dynamic_set,
    static,
    static_set,
)
from planner.problem import Problem, StateView, StateWriter


def _inventory_domain() -> Domain:
    d = Domain("inventory")
    d.entity_type("Room", size=static("number"))
    d.entity_type(
        "Robot", agent=True,
        room=dynamic("Room"), tools=static_set("str"), carrying=dynamic_set("str"), charge=dynamic("number", default=10),
    )
    return d


def _problem(domain: Domain) -> Problem:
    problem = Problem(domain, "inventory")
    problem.add("hall", "Room", size=3)
    problem.add("lab", "Room", size=5)
    problem.add("r1", "Robot", room="hall", tools=["gripper"])
    return problem


def test_static_and_dynamic_atomic_and_set_attributes():
    problem = _problem(_inventory_domain())
    problem.insert("r1", "tools", "camera")  # HATP's <<= on a set attribute
    state = problem.initial_state()
    view = state.view()
    assert view.get("r1", "tools") == frozenset({"gripper", "camera"})
    assert view.has("r1", "tools", "camera")  # HATP's >> membership
    assert view.get("r1", "charge") == 10  # dynamic default
    assert view.get("r1", "carrying") == frozenset()
    assert view["hall"].size == 3
    assert ("r1", "tools") not in state.dynamic  # static facts are not copied into states
    assert ("r1", "room") in state.dynamic


def test_writer_insert_remove_and_reads_are_recorded():
    problem = _problem(_inventory_domain())
    state = problem.initial_state()
    reads, writes = set(), set()
    dynamic_values = dict(state.dynamic)
    writer = StateWriter(problem.schema(), dynamic_values, reads, writes)
    writer.insert("r1", "carrying", "box")
    writer.insert("r1", "carrying", "key")
    writer.remove("r1", "carrying", "box")
    writer.set("r1", "room", "lab")
    assert dynamic_values[("r1", "carrying")] == frozenset({"key"})
    assert writes == {("r1", "carrying"), ("r1", "room")}
    assert ("r1", "carrying") in reads  # insert reads the old set
    assert state.dynamic[("r1", "room")] == "hall"  # the original state is untouched


def test_conditions_hold_describe_and_explain():
    domain = _inventory_domain()
    problem = _problem(domain)
    context = CompileContext(domain, {"r": "Robot", "x": "Room"}, "test")
    view = StateView(problem.schema(), problem.initial_state().dynamic)
    binding = {"r": "r1", "x": "lab"}
    at_lab = Eq("?r.room", "?x").compile(context)
    assert not at_lab.holds(view, binding)
    assert at_lab.describe(binding) == "r1.room == lab"
    assert at_lab.explain(view, binding) == "r1.room == lab (is hall)"
    has_gripper = In("gripper", "?r.tools").compile(context)
    assert has_gripper.holds(view, binding)
    assert NotIn("camera", "?r.tools").compile(context).holds(view, binding)
    assert Not(Eq("?r.room", "?x")).compile(context).holds(view, binding)
    assert AnyOf(Eq("?r.room", "?x"), Eq("?r.room", "hall")).compile(context).holds(view, binding)
    chain = Eq("?r.room.size", 3).compile(context)  # chains follow entity references
    assert chain.holds(view, binding)


def test_forall_and_partial_ordering_compile_in_topological_order():
    d = Domain("order")
    d.entity_type("Agent", agent=True, done=dynamic_set("str"))
    d.add(
        Task("Top", {"a": "Agent"}),
        Action("step", {"a": "Agent", "n": "str"}, agents=("a",), effects=[Insert("?a.done", "?n")]),
        Method(
            "Steps", "Top",
            subtasks=[
                Subtask(3, "step", "?a", "c", after=(1, 2)),
                Subtask(1, "step", "?a", "a"),
                Subtask(2, "step", "?a", "b", after=(1,)),
            ],
        ),
    )
    method = d.compile().tasks["Top"].methods[0]
    assert [template.id for template in method.subtasks] == [1, 2, 3]
    assert method.subtasks[2].after == (1, 2)


def test_cyclic_ordering_is_reported_with_the_cycle():
    d = Domain("cycle")
    d.entity_type("Agent", agent=True, n=dynamic("number", default=0))
    d.add(
        Task("Top", {"a": "Agent"}),
        Action("tick", {"a": "Agent"}, agents=("a",)),
        Method("Loop", "Top", subtasks=[Subtask(1, "tick", "?a", after=(2,)), Subtask(2, "tick", "?a", after=(1,))]),
    )
    with pytest.raises(CyclicOrderingError, match=r"method Loop: subtask ordering has a cycle: 1 after 2 after 1"):
        d.compile()


def test_undefined_attribute_in_a_term_suggests_the_right_name():
    d = _inventory_domain()
    d.add(Action("go", {"r": "Robot", "x": "Room"}, agents=("r",), preconditions=[Eq("?r.rooom", "?x")]))
    with pytest.raises(UndefinedAttributeError, match=r"action go: .*no attribute 'rooom' \(did you mean 'room'\?\)"):
        d.compile()


def test_undefined_parameter_and_type_and_task():
    d = _inventory_domain()
    d.add(Action("go", {"r": "Robot"}, agents=("r",), effects=[Assign("?r.room", "?dest")]))
    with pytest.raises(UndefinedParameterError, match=r"\?dest, which is not a parameter"):
        d.compile()
    d2 = _inventory_domain()
    d2.add(Action("go", {"r": "Robot", "x": "Rom"}, agents=("r",)))
    with pytest.raises(UndefinedTypeError, match=r"unknown type 'Rom' \(did you mean 'Room'\?\)"):
        d2.compile()
    d3 = _inventory_domain()
    d3.add(Task("T", {"r": "Robot"}), Method("M", "T", subtasks=[Subtask(1, "gooo", "?r")]),
           Action("goo", {"r": "Robot"}, agents=("r",)))
    with pytest.raises(UndefinedTaskError, match=r"calls 'gooo', which is neither an action nor a compound task \(did you mean 'goo'\?\)"):
        d3.compile()


def test_compound_task_without_method_and_wrong_arity():
    d = _inventory_domain()
    d.add(Task("Lonely", {}))
    with pytest.raises(UndefinedTaskError, match=r"compound task 'Lonely' has no method"):
        d.compile()
    d2 = _inventory_domain()
    d2.add(Task("T", {"r": "Robot"}), Action("go", {"r": "Robot", "x": "Room"}, agents=("r",)),
           Method("M", "T", subtasks=[Subtask(1, "go", "?r")]))
    with pytest.raises(ArityError, match=r"calls go with 1 argument\(s\); it takes 2"):
        d2.compile()


def test_write_to_static_attribute_is_rejected_everywhere():
    d = _inventory_domain()
    d.add(Action("grow", {"r": "Robot", "x": "Room"}, agents=("r",), effects=[Assign("?x.size", 9)]))
    with pytest.raises(StaticAttributeWriteError, match=r"action grow: effect writes '\?x.size', a static attribute"):
        d.compile()
    d2 = _inventory_domain()
    d2.add(Action("paint", {"r": "Robot"}, agents=("r",), effects=[Insert("?r.tools", "brush")]))
    with pytest.raises(StaticAttributeWriteError, match=r"action paint: effect writes '\?r.tools'"):
        d2.compile()
    # at run time, through a Python effect
    problem = _problem(_inventory_domain())
    writer = StateWriter(problem.schema(), dict(problem.initial_state().dynamic), set(), set())
    with pytest.raises(StaticAttributeWriteError, match=r"writes hall.size, a static attribute"):
        writer.set("hall", "size", 4)
    # in the problem: static attributes are set once
    with pytest.raises(StaticAttributeWriteError, match=r"hall.size is static and was already initialised"):
        problem.set("hall", "size", 4)


def test_set_operations_on_atomic_attributes_are_rejected():
    d = _inventory_domain()
    d.add(Action("stack", {"r": "Robot"}, agents=("r",), effects=[Insert("?r.charge", 1)]))
    with pytest.raises(AttributeKindError, match=r"Insert on '\?r.charge'"):
        d.compile()
    d2 = _inventory_domain()
    d2.add(Action("drop", {"r": "Robot"}, agents=("r",), effects=[Remove("?r.room", "hall")]))
    with pytest.raises(AttributeKindError):
        d2.compile()


def test_undefined_entity_in_facts_and_at_run_time():
    problem = _problem(_inventory_domain())
    with pytest.raises(UndefinedEntityError, match=r"entity 'hal' is not declared .*did you mean 'hall'"):
        problem.set("hal", "size", 2)
    with pytest.raises(UndefinedEntityError, match=r"refers to 'attic', which is not a declared entity"):
        problem.add("r3", "Robot", room="attic")
        problem.schema()
    view = StateView(_problem(_inventory_domain()).schema(), {})
    with pytest.raises(UndefinedEntityError):
        view.get("ghost", "room")


def test_reading_an_uninitialised_attribute_says_how_to_fix_it():
    d = _inventory_domain()
    problem = Problem(d, "p")
    problem.add("hall", "Room", size=1)
    problem.add("r1", "Robot")
    with pytest.raises(UninitialisedAttributeError, match=r"r1.room \(dynamic atomic\) has no value: set it"):
        problem.initial_state().view().get("r1", "room")


def test_python_effects_and_attr_terms():
    d = Domain("counter")
    d.entity_type("Counter", value=dynamic("number", default=0))
    d.entity_type("Agent", agent=True)
    d.add(
        Action(
            "bump", {"a": "Agent"}, agents=("a",),
            preconditions=[Eq(Attr("c1", "value"), 0)],
            effects=[Update("double c1", lambda writer, binding: writer.set("c1", "value", writer.get("c1", "value") + 2))],
        )
    )
    compiled = d.compile().actions["bump"]
    problem = Problem(d)
    problem.add("c1", "Counter")
    problem.add("a", "Agent")
    values = dict(problem.initial_state().dynamic)
    view = StateView(problem.schema(), values)
    assert compiled.preconditions[0].holds(view, {"a": "a"})
    compiled.effects[0].apply(StateWriter(problem.schema(), values, set(), set()), {"a": "a"})
    assert values[("c1", "value")] == 2


def test_foreach_over_set_term_and_type():
    d = Domain("loop")
    d.entity_type("Item", marked=dynamic("bool", default=False))
    d.entity_type("Bag", items=static_set("Item"))
    d.entity_type("Agent", agent=True)
    d.add(
        Task("MarkBag", {"a": "Agent", "b": "Bag"}),
        Action("mark", {"a": "Agent", "i": "Item"}, agents=("a",), effects=[Assign("?i.marked", True)]),
        Method("Each", "MarkBag", subtasks=[ForEach(1, "i", "?b.items", "mark", ("?a", "?i"), sequential=True)]),
    )
    problem = Problem(d)
    for name in ("i3", "i1", "i2"):
        problem.add(name, "Item")
    problem.add("bag", "Bag", items=["i1", "i3"])
    problem.add("worker", "Agent")
    problem.set_task("MarkBag", "worker", "bag")
    from planner.search import Planner

    plan = Planner(problem).plan().best
    # members in declaration order (i3 before i1), one after the other
    assert [a.args[1] for a in plan.actions] == ["i3", "i1"]
    assert plan.actions[1].start == plan.actions[0].end
