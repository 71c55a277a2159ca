"""The interdependence-analysis table: semantics, rendering, and how it drives the planner."""

from __future__ import annotations

import dataclasses

import pytest

from planner.errors import DomainError, NoApplicableDecompositionError
from planner.hut import hut_ia_table, hut_social_rules
from planner.ia import OPD, Colour, IACell, cell, table_from_rows
from planner.lang import Action, Assign, Domain, Eq, IAUse, Method, Subtask, Task, dynamic, static
from planner.problem import Problem
from planner.search import Planner, SearchConfig
from planner.social import SocialRules


def _table(identify_uav: str = "yellow"):
    return table_from_rows(
        members=("Boss", "Drone"),
        member_attribute="kind",
        stages=[("work", [
            ("inspect", "look at the thing",
             {"Boss": cell("green", "orange", 0.9, 0.8), "Drone": cell(identify_uav, "red", 0.6)},
             OPD(("video shared",), ("route announced",), ("boss can stop it",))),
        ])],
    )


def _domain() -> Domain:
    d = Domain("inspection")
    d.entity_type("Agent", agent=True, kind=static("str"), cost=static("number"))
    d.entity_type("Thing", inspected=dynamic("bool", default=False))
    d.add(
        Task("Inspect", {"t": "Thing"}),
        Action("inspect", {"a": "Agent", "t": "Thing"}, agents=("a",), effects=[Assign("?t.inspected", True)],
               cost=lambda view, b: view.get(b["a"], "cost")),
        Action("inspect_helped", {"a": "Agent", "s": "Agent", "t": "Thing"}, agents=("a", "s"),
               effects=[Assign("?t.inspected", True)], cost=lambda view, b: view.get(b["a"], "cost") + 0.5),
        Method("Alone", "Inspect", goal=[Eq("?t.inspected", True)], variables={"a": "Agent"},
               subtasks=[Subtask(1, "inspect", "?a", "?t")], ia=[IAUse("inspect", "?a")]),
        Method("Helped", "Inspect", goal=[Eq("?t.inspected", True)], variables={"a": "Agent", "s": "Agent"},
               subtasks=[Subtask(1, "inspect_helped", "?a", "?s", "?t")], ia=[IAUse("inspect", "?a", ("?s",))]),
    )
    return d


def _problem(table) -> Problem:
    problem = Problem(_domain(), "inspection")
    problem.add("boss", "Agent", kind="Boss", cost=5.0)
    problem.add("drone", "Agent", kind="Drone", cost=1.0)
    problem.add("thing", "Thing")
    problem.set_task("Inspect", "thing")
    problem.ia_table = table
    return problem


def test_cells_roles_and_permissions():
    green = cell("green", "orange", 0.9)
    assert green.role == "performer" and green.can_perform_alone and green.can_support
    yellow = cell("yellow")
    assert yellow.can_perform_supported and not yellow.can_perform_alone and not yellow.can_support
    supporter = cell("red", "orange")
    assert supporter.role == "supporter" and supporter.supporting_capacity == 0.5  # default for orange
    assert IACell().role == "none"
    with pytest.raises(DomainError, match="capacity must lie in"):
        cell("green", capacity=1.5)
    with pytest.raises(ValueError):
        cell("purple")


def test_table_answers_who_may_perform_and_support():
    problem = _problem(_table())
    view = problem.initial_state().view()
    table = problem.ia_table
    assert table.column_for("drone", view) == "Drone"
    assert table.may_perform("inspect", "boss", view, supported=False) is None
    assert table.may_perform("inspect", "drone", view, supported=False) == "IA: drone needs support to perform inspect (yellow)"
    assert table.may_perform("inspect", "drone", view, supported=True) is None
    assert table.may_support("inspect", "boss", view) is None
    assert "cannot support" in table.may_support("inspect", "drone", view)
    # capacities and threat give the success probability
    p = table.success_probability("inspect", "drone", ["boss"], view, threat=0.5)
    assert p == pytest.approx(1 - (1 - 0.6 * 0.5) * (1 - 0.8 * 0.5))
    with pytest.raises(DomainError, match="no subtask 'inspekt' \\(did you mean 'inspect'\\?\\)"):
        table.subtask("inspekt")


def test_planner_follows_the_table():
    # drone is cheap but yellow: it may only inspect with the boss's support
    best = Planner(_problem(_table("yellow")), SearchConfig(social=SocialRules.none())).plan().best
    assert [(a.name, a.args) for a in best.actions] == [("inspect_helped", ("drone", "boss", "thing"))]
    # green drone inspects alone (cheapest)
    best = Planner(_problem(_table("green")), SearchConfig(social=SocialRules.none())).plan().best
    assert [(a.name, a.args) for a in best.actions] == [("inspect", ("drone", "thing"))]
    # red drone: only the boss, alone
    best = Planner(_problem(_table("red")), SearchConfig(social=SocialRules.none())).plan().best
    assert [(a.name, a.args) for a in best.actions] == [("inspect", ("boss", "thing"))]
    # without a table nothing is pruned: the drone alone
    best = Planner(_problem(None), SearchConfig(social=SocialRules.none())).plan().best
    assert [(a.name, a.args) for a in best.actions] == [("inspect", ("drone", "thing"))]


def test_table_ruling_everyone_out_explains_why():
    table = table_from_rows(("Boss", "Drone"), [("work", [("inspect", "", {}, OPD())])], member_attribute="kind")
    with pytest.raises(NoApplicableDecompositionError) as caught:
        Planner(_problem(table)).plan()
    text = str(caught.value)
    assert "IA: boss has no capability to perform inspect (red)" in text
    assert "Inspect(thing)" in text


def test_domain_subtasks_must_be_in_the_table():
    table = table_from_rows(("Boss", "Drone"), [("work", [("look", "", {}, OPD())])], member_attribute="kind")
    with pytest.raises(DomainError, match="method Alone refers to IA subtask 'inspect', which the IA table does not list"):
        Planner(_problem(table))


def test_html_and_terminal_rendering():
    table = hut_ia_table()
    html = table.to_html()
    assert html.startswith("<!DOCTYPE html>")
    for stage in ("planning", "reconnaissance", "attack", "assessment"):
        assert '<td class="stage" rowspan="' in html and f">{stage}</td>" in html
    assert "#4caf50" in html and "#e53935" in html and "#ffeb3b" in html and "#ff9800" in html
    assert "operator confirms or rejects the identification" in html
    coloured = table.to_terminal(color=True)
    assert "\x1b[42m" in coloured and "\x1b[41m" in coloured
    plain = table.to_terminal(color=False)
    assert "\x1b[" not in plain
    identify_row = next(line for line in plain.splitlines() if " identify " in f" {line} ")
    assert identify_row.split()[-6:] == ["G", "O", "Y", "R", "Y", "R"]
    data = table.to_dict()
    assert data["stages"][1]["subtasks"][1]["cells"]["UAV_Z"]["performer"] == "yellow"


def test_hut_table_changes_the_plan(hut5_result):
    best = hut5_result.best
    strikers = {a.args[0] for a in best.actions if a.name == "strike"}
    assert strikers == {"UAVzd1", "UAVzd2"}  # by default the UAV_ZDs strike; the MAV stays back
    assert {a.args[1] for a in best.actions if a.name == "identify_confirmed"} == {"MAV"}
    # Without the MAV's support in identification, only a green performer may identify alone:
    # the MAV itself must fly there.
    table = hut_ia_table()
    identify = table.subtask("identify")
    identify.cells["MAV"] = dataclasses.replace(identify.cells["MAV"], supporter=Colour.RED)
    result = Planner(_hut_problem_with(table), SearchConfig(social=SocialRules.none(), max_nodes=30_000)).plan()
    assert not any(a.name == "identify_confirmed" for a in result.best.actions)
    assert {a.args[0] for a in result.best.actions if a.name == "identify"} == {"MAV"}
    assert any(a.name == "fly_to" and a.args[0] == "MAV" for a in result.best.actions)


def test_hut_table_ruling_out_uav_strikes_leaves_too_few_missiles():
    table = hut_ia_table()
    strike = table.subtask("strike")
    strike.cells["UAV_ZD"] = dataclasses.replace(strike.cells["UAV_ZD"], performer=Colour.RED)
    with pytest.raises(NoApplicableDecompositionError) as caught:
        Planner(_hut_problem_with(table), SearchConfig(social=SocialRules.none(), optimise=False)).plan()
    text = str(caught.value)
    # the MAV's 2 missiles went to the first target, nobody else may strike the second
    assert "deepest failing compound task: Attack(CT1)" in text
    assert "IA: UAVzd1 has no capability to perform strike (red)" in text
    assert "Strike(?t=CT1, ?a=MAV): MAV.missiles >= CT1.missiles_needed (is 0)" in text


def test_hut_table_lets_uav_z_search_alone_when_green():
    table = hut_ia_table()
    search = table.subtask("search")
    problem_default = _hut_problem_with(hut_ia_table())
    planner = Planner(problem_default, SearchConfig(optimise=False))
    assert planner.ia.may_perform("search", "UAVz1", problem_default.initial_state().view(), supported=False)
    search.cells["UAV_Z"] = dataclasses.replace(search.cells["UAV_Z"], performer=Colour.GREEN)
    problem = _hut_problem_with(table)
    result = Planner(problem, SearchConfig(social=hut_social_rules(), k_best=1, max_nodes=30_000)).plan()
    solo = [a for a in result.best.actions if a.name == "search"]
    assert any(a.args[0].startswith("UAVz") for a in solo)


def _hut_problem_with(table):
    from hut_mj.mission.world import build_world, initial_snapshot
    from planner.hut import build_problem

    return build_problem(build_world(initial_snapshot(0)), ia_table=table)
