"""The HUT domain: the paper's mission, a valid (optimal) plan, larger teams, replanning."""

from __future__ import annotations

import math

import pytest

from planner.errors import DomainError
from planner.hut import (
    hut_social_rules,
    AircraftLost,
    CommFailure,
    HUTScenario,
    TargetDestroyed,
    ThreatUnit,
    build_problem,
    combined_threat,
    mission_accomplished,
    replan_after,
)
from planner.plan import PlannedAction, validate_plan
from planner.problem import StateView, StateWriter, WorldState
from planner.replan import kept_actions
from planner.search import Planner, SearchConfig
from planner.social import SocialRules

ARMED = {"MAV", "UAVzd1", "UAVzd2"}


def _final_state(problem, plan, changes_at=()):
    """Execute the plan event by event and return the final state."""
    domain = problem.domain.compile()
    state = problem.initial_state()
    events = [(a.end, 1, a.index, a) for a in plan.actions] + [(t, 0, -1, c) for t, c in changes_at]
    for _, kind, _, payload in sorted(events, key=lambda e: (e[0], e[1], e[2])):
        if kind == 0:
            state = state.with_changes(payload)
            continue
        action: PlannedAction = payload
        compiled = domain.actions[action.name]
        dynamic = dict(state.dynamic)
        writer = StateWriter(problem.schema(), dynamic, set(), set())
        for effect in compiled.effects:
            effect.apply(writer, dict(zip(compiled.params, action.args)))
        state = WorldState(problem.schema(), dynamic)
    return state


def test_the_paper_team_and_mission(hut5_problem):
    view = hut5_problem.initial_state().view()
    assert hut5_problem.agents == ("MAV", "UAVz1", "UAVzd1", "UAVz2", "UAVzd2")
    assert view.get("Formation1", "members") == frozenset({"UAVz1", "UAVzd1"})
    assert view.get("Formation2", "members") == frozenset({"UAVz2", "UAVzd2"})
    assert sorted(view.get("Mission", "locations")) == ["TL1", "TL2", "TL3", "TL4"]
    assert sorted(view.get("Mission", "targets")) == ["CT1", "CT2"]
    assert {a: view.get(a, "missiles") for a in hut5_problem.agents} == {
        "MAV": 2, "UAVz1": 0, "UAVzd1": 2, "UAVz2": 0, "UAVzd2": 2}
    assert view.get("MAV", "ew_pod") and not view.get("UAVzd1", "ew_pod")
    assert "wide_area" in view.get("UAVz1", "sensors") and "wide_area" not in view.get("UAVzd1", "sensors")
    assert {view.get(a, "area") for a in ("TL1", "TL2", "TL3", "TL4")} == {"A1", "A2", "A3", "A4"}


def test_best_plan_is_valid_optimal_and_accomplishes_the_mission(hut5_problem, hut5_result):
    assert hut5_result.optimal
    best = hut5_result.best
    assert validate_plan(hut5_problem, best) == []
    final = _final_state(hut5_problem, best).view()
    assert mission_accomplished(final)
    assert all(not final.get(a, "airborne") and final.get(a, "position") == "Base" for a in hut5_problem.agents)
    assert all(final.get(a, "missiles") >= 0 for a in hut5_problem.agents)
    assert len(hut5_result.plans) == 2 and hut5_result.plans[1].cost.total >= best.cost.total


def test_weapons_and_sensors_constrain_who_does_what(hut5_problem, hut5_result):
    view = hut5_problem.initial_state().view()
    for action in hut5_result.best.actions:
        if action.name == "strike":
            assert action.args[0] in ARMED
        if action.name in ("search", "search_escorted"):
            assert "wide_area" in view.get(action.args[0], "sensors")
        if action.name in ("jam", "fire_arm"):
            assert view.get(action.args[0], "ew_pod")
        if action.name == "assess":
            assert view.get(action.args[0], "kind") == "UAV_Z"  # the IA table: only UAV_Z alone


def test_every_stream_meets_its_preconditions_in_order(hut5_problem, hut5_result):
    # Replay each agent's stream in time order on top of the whole plan's other effects:
    # validate_plan checks every precondition when each action starts; here we also check the
    # streams never overlap and that durations follow distances and speeds.
    best = hut5_result.best
    tables = hut5_problem.schema().static[("Mission", "tables")]
    positions = {a: "Base" for a in hut5_problem.agents}
    for agent, stream in best.streams().items():
        for before, after in zip(stream, stream[1:]):
            assert after.start >= before.end - 1e-9
        for action in stream:
            if action.name == "fly_to" and action.args[0] == agent:
                speed = hut5_problem.schema().static[(agent, "speed")]
                distance = tables.distance[(positions[agent], action.args[1])]
                assert action.duration == pytest.approx(distance / speed)
                positions[agent] = action.args[1]
            if action.name == "return_to_base" and action.args[0] == agent:
                positions[agent] = "Base"


def test_plan_tree_goes_from_whole_mission_to_actions(hut5_result):
    best = hut5_result.best
    root = best.tree[best.root]
    assert root.task == "WholeMission" and root.method == "Mission"
    level_two = {best.tree[c].task for c in root.children}
    assert {"PlanMission", "ClearLocation", "ReturnAll"} <= level_two
    multi_agent = [n for n in best.tree.values() if n.kind == "method" and len(n.agents) > 1]
    assert any(n.task == "Neutralise" for n in multi_agent)
    assert all(best.tree[a.task_id].kind == "action" for a in best.actions)


@pytest.mark.parametrize("size", [10, 20])
def test_larger_teams_plan_validly(size):
    problem = build_problem(HUTScenario(size))
    assert len(problem.agents) == size
    assert "MAV2" in problem.agents and f"UAVzd{2 * size // 5}" in problem.agents
    result = Planner(problem, SearchConfig(social=SocialRules.none(), optimise=False)).plan()
    assert validate_plan(problem, result.best) == []
    assert mission_accomplished(_final_state(problem, result.best).view())


def test_team_size_must_be_a_multiple_of_five():
    with pytest.raises(DomainError, match="multiple of 5"):
        HUTScenario(7)


def test_threat_model_shape():
    sam = ThreatUnit("SAM", 0.0, 0.0, radar_range=25.0, kill_range=15.0, no_escape_range=6.0)
    assert sam.threat(30.0) == 0.0
    assert sam.threat(20.0) == pytest.approx(0.15)  # halfway through the radar zone
    assert sam.threat(15.0) == pytest.approx(0.3)
    assert sam.threat(10.5) == pytest.approx(0.65)  # halfway through the kill zone
    assert sam.threat(3.0) == 1.0
    radar = ThreatUnit("R", 10.0, 0.0, radar_range=20.0)
    ts = combined_threat([sam, radar], 10.0, 0.0)
    assert ts == pytest.approx(1 - (1 - sam.threat(10.0)) * (1 - 0.3))
    assert 0.0 <= ts <= 1.0 and not math.isnan(ts)


# ---- replanning --------------------------------------------------------------------------


def _new(plan):
    return [a for a in plan.actions if not a.executed]


def test_replanning_after_an_aircraft_loss(hut5_problem, hut5_result):
    previous = hut5_result.best
    at = 12.0
    event = AircraftLost("UAVzd1")
    result = replan_after(hut5_problem, previous, at, [event])
    plan = result.best
    kept = [a for a in plan.actions if a.executed]
    assert [a.label for a in kept] == [a.label for a in kept_actions(previous, at, ["UAVzd1"])]
    assert all(a.start < at for a in kept)
    # the lost aircraft's unfinished joint search was dropped with it
    assert not any("UAVzd1" in a.agents and a.end > at for a in kept)
    assert all(a.start >= at - 1e-9 for a in _new(plan))
    assert not any("UAVzd1" in a.agents for a in _new(plan))
    assert validate_plan(hut5_problem, plan, [(at, event.changes())]) == []
    final = _final_state(hut5_problem, plan, [(at, event.changes())]).view()
    assert mission_accomplished(final)
    assert final.get("UAVzd1", "status") == "lost"


def test_replanning_after_a_communication_failure(hut5_problem, hut5_result):
    at = 12.0
    event = CommFailure("UAVz1")
    plan = replan_after(hut5_problem, hut5_result.best, at, [event]).best
    assert {a.name for a in _new(plan) if "UAVz1" in a.agents} <= {"return_to_base"}
    assert validate_plan(hut5_problem, plan, [(at, event.changes())]) == []
    assert mission_accomplished(_final_state(hut5_problem, plan, [(at, event.changes())]).view())


def test_replanning_when_a_target_is_already_destroyed(hut5_problem, hut5_result):
    at = 12.0
    event = TargetDestroyed("CT2")
    plan = replan_after(hut5_problem, hut5_result.best, at, [event]).best
    new = _new(plan)
    assert not any(a.name in ("strike", "jam", "fire_arm", "identify", "identify_confirmed") and
                   ("CT2" in a.args or "TL3" in a.args) for a in new)
    assert any(a.name == "assess" and a.args[1] == "CT2" for a in new)  # it must still be assessed
    assert validate_plan(hut5_problem, plan, [(at, event.changes())]) == []
    # the replanned mission is cheaper than the original (a strike less)
    assert plan.cost.total < hut5_result.best.cost.total


def test_replanning_after_the_end_keeps_everything(hut5_problem, hut5_result):
    previous = hut5_result.best
    plan = replan_after(hut5_problem, previous, previous.makespan + 1.0, []).best
    assert [a.label for a in plan.actions] == [a.label for a in previous.actions]
    assert all(a.executed for a in plan.actions)
    assert plan.cost.total == pytest.approx(previous.cost.total)


def test_domain_lower_bounds_are_admissible(hut5_problem, hut5_result):
    # Without the HUT lower bounds (and the partial balance bound) the search is larger but
    # must prove the same optimum: the bounds only prune, they never cut the best plan.
    config = SearchConfig(social=hut_social_rules(), lower_bounds=False, max_nodes=400_000)
    unbounded = Planner(hut5_problem, config).plan()
    assert unbounded.optimal
    assert unbounded.best.cost.total == pytest.approx(hut5_result.best.cost.total)
    assert unbounded.stats.nodes_expanded > hut5_result.stats.nodes_expanded


def test_action_min_costs_never_exceed_the_actual_costs(hut5_problem, hut5_result):
    # The min costs of the HUT actions (least threat at their place) must bound the cost every
    # planned action really had, in the optimal plans and in the first plan in declaration order.
    domain = hut5_problem.domain.compile()
    view = StateView(hut5_problem.schema(), hut5_problem.initial_state().dynamic)
    first = Planner(hut5_problem, SearchConfig(social=SocialRules.none(), optimise=False)).plan()
    checked = set()
    for plan in list(hut5_result.plans) + [first.best]:
        for action in plan.actions:
            compiled = domain.actions[action.name]
            bound = compiled.min_cost(view, dict(zip(compiled.params, action.args)))
            assert bound <= action.cost + 1e-9, (action.name, action.args, bound, action.cost)
            if bound > 0:
                checked.add(action.name)
    assert {"search", "search_escorted", "strike", "assess"} <= checked


def test_neutralise_bound_is_the_sum_of_its_subtask_bounds(hut5_problem):
    domain = hut5_problem.domain.compile()
    view = StateView(hut5_problem.schema(), hut5_problem.initial_state().dynamic)
    for target in hut5_problem.schema().by_type["Target"]:
        parts = [domain.tasks[name].lower_bound(view, {"t": target}) for name in ("Identify", "Attack", "Assess")]
        assert all(part > 0 for part in parts)
        assert domain.tasks["Neutralise"].lower_bound(view, {"t": target}) == pytest.approx(sum(parts))
