"""The search on small domains with known optimal plans."""

from __future__ import annotations

import pytest

from planner.errors import DomainError, NoApplicableDecompositionError, NoPlanFoundError
from planner.lang import Action, Assign, Domain, Eq, Method, Subtask, Task, dynamic, static
from planner.plan import validate_plan
from planner.problem import Problem
from planner.search import Planner, SearchConfig
from planner.social import SocialRule, SocialRules, UndesirableSequence
from planner_domains import delivery_problem, workshop_problem

NO_RULES = SocialRules.none()


def _streams(plan):
    return {agent: [a.label for a in stream] for agent, stream in plan.streams().items()}


def test_delivery_optimum_and_k_best_are_the_known_plans():
    result = Planner(delivery_problem(), SearchConfig(social=NO_RULES, k_best=3)).plan()
    assert result.optimal
    assert [round(p.cost.total, 6) for p in result.plans] == [24.0, 34.0, 54.0]
    best = result.best
    assert _streams(best) == {
        "r1": ["pick(r1, p1)", "move(r1, A, B)", "drop(r1, p1)"],
        "r2": ["pick(r2, p2)", "move(r2, C, B)", "drop(r2, p2)"],
    }
    # both robots work in parallel from time 0; r1 moves at speed 2, r2 at speed 1
    streams = best.streams()
    assert [(a.start, a.end) for a in streams["r1"]] == [(0, 1), (1, 6), (6, 7)]
    assert [(a.start, a.end) for a in streams["r2"]] == [(0, 1), (1, 11), (11, 12)]
    assert best.makespan == 12
    # drop reads what pick and move wrote: causal links inside each stream, none across
    assert {(best.actions[l.producer].name, best.actions[l.consumer].name) for l in best.links} == {
        ("pick", "drop"), ("move", "drop")}
    assert not any(link.crosses_agents for link in best.links)
    assert validate_plan(delivery_problem(), best) == []
    assert [p.rank for p in result.plans] == [1, 2, 3]


def test_same_inputs_give_the_same_plan():
    first = Planner(delivery_problem(), SearchConfig(k_best=2)).plan()
    second = Planner(delivery_problem(), SearchConfig(k_best=2)).plan()
    assert [p.to_dict() for p in first.plans] == [p.to_dict() for p in second.plans]


def test_plans_do_not_depend_on_the_hash_seed():
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    here = Path(__file__).resolve().parent
    script = (
        "import json, sys; sys.path.insert(0, sys.argv[1]);"
        "from planner_domains import workshop_problem;"
        "from planner.search import Planner, SearchConfig;"
        "from planner.social import SocialRules;"
        "parts = [(f'p{i}', {'needs': f'p{i-1}'} if i else {}) for i in range(4)];"
        "workers = [('A', {'rate': 1.0}), ('B', {'rate': 1.1}), ('C', {'rate': 1.2})];"
        "r = Planner(workshop_problem(parts, workers), SearchConfig(social=SocialRules(), k_best=3)).plan();"
        "print(json.dumps([p.to_dict() for p in r.plans], sort_keys=True))"
    )
    outputs = set()
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        done = subprocess.run([sys.executable, "-c", script, str(here)], capture_output=True, text=True, env=env,
                              cwd=here.parents[1], timeout=60)
        assert done.returncode == 0, done.stderr
        outputs.add(done.stdout)
    assert len(outputs) == 1
    assert len(json.loads(outputs.pop())) == 3


def test_first_plan_mode_follows_declaration_order():
    result = Planner(delivery_problem(), SearchConfig(social=NO_RULES, optimise=False)).plan()
    assert not result.optimal
    # r1 is declared first, so it delivers p1 and then p2 as well
    assert [a.label for a in result.best.actions][:3] == ["pick(r1, p1)", "move(r1, A, B)", "drop(r1, p1)"]
    assert result.best.cost.total == 34.0


def test_node_bound_returns_the_best_so_far_unproved():
    parts = [(f"p{i}", {}) for i in range(6)]
    workers = [(f"w{i}", {"rate": 1.0 + i / 10}) for i in range(3)]
    rules = SocialRules(effort_balance=1.0)
    full = Planner(workshop_problem(parts, workers), SearchConfig(social=rules)).plan()
    assert full.optimal and full.best.cost.total == pytest.approx(6.6)  # 2 parts each: 2 + 2.2 + 2.4
    bounded = Planner(workshop_problem(parts, workers), SearchConfig(social=rules, max_nodes=80)).plan()
    assert bounded.stats.limit_reached == "nodes"
    assert not bounded.optimal
    assert bounded.stats.nodes_expanded == 80
    assert bounded.best.cost.total >= full.best.cost.total
    # stopped before any plan: the first plan in declaration order is returned instead
    tiny = Planner(workshop_problem(parts, workers), SearchConfig(social=rules, max_nodes=10)).plan()
    assert tiny.stats.fallback_first_plan and not tiny.optimal
    assert [a.agents[0] for a in tiny.best.actions] == ["w0"] * 6
    with pytest.raises(NoPlanFoundError, match="stopped at its nodes limit after 3 expansions") as caught:
        Planner(workshop_problem(parts, workers), SearchConfig(social=rules, optimise=False, max_nodes=3)).plan()
    assert caught.value.limit_reached


TWO_PARTS = [("p1", {}), ("p2", {})]
CHEAP_AND_DEAR = [("A", {"rate": 1.0}), ("B", {"rate": 1.25})]


def test_effort_balance_changes_the_winner():
    problem = workshop_problem(TWO_PARTS, CHEAP_AND_DEAR)
    alone = Planner(problem, SearchConfig(social=NO_RULES)).plan().best
    assert _streams(alone) == {"A": ["make(A, p1)", "make(A, p2)"], "B": []}
    balanced = Planner(problem, SearchConfig(social=SocialRules(wasted_time=0, effort_balance=1.0, intricacy=0))).plan()
    best = balanced.best
    # A alone: 2.0 + std(2, 0) = 3.0; split: 2.25 + 0 -> the split wins
    assert sorted(map(tuple, _streams(best).values())) == [("make(A, p1)",), ("make(B, p2)",)]
    assert best.cost.total == pytest.approx(2.25)
    assert best.cost.rules["effort_balance"].raw == 0.0


def test_intricacy_changes_the_winner_back():
    parts = [("p1", {}), ("p2", {"needs": "p1"})]  # p2 reads p1.done: a causal link
    problem = workshop_problem(parts, CHEAP_AND_DEAR)
    rules = SocialRules(wasted_time=0, effort_balance=1.0, intricacy=0)
    split = Planner(problem, SearchConfig(social=rules)).plan().best
    assert len({a.agents for a in split.actions}) == 2
    assert [link.crosses_agents for link in split.links] == [True]
    coupled = Planner(problem, SearchConfig(social=SocialRules(wasted_time=0, effort_balance=1.0, intricacy=2.0))).plan()
    best = coupled.best
    # split: 2.25 + 2 (one crossing link) = 4.25 > A alone: 2.0 + 1.0 -> A does both
    assert _streams(best)["A"] == ["make(A, p1)", "make(A, p2)"]
    assert best.cost.total == pytest.approx(3.0)
    assert best.cost.rules["intricacy"].raw == 0.0


def test_wasted_time_prefers_the_agent_that_need_not_wait():
    # A does a long job, B a short one; "finish" needs A's job. B finishing is cheaper, but B
    # would wait for A's job: with the wasted-time rule A finishes instead.
    d = Domain("relay")
    d.entity_type("Worker", agent=True)
    d.entity_type("Flag", up=dynamic("bool", default=False))
    d.add(
        Task("Job", {}),
        Action("long", {"w": "Worker"}, agents=("w",), effects=[Assign(_flag("f1"), True)], cost=1.0, duration=10.0),
        Action("short", {"w": "Worker"}, agents=("w",), effects=[Assign(_flag("f0"), True)], cost=1.0, duration=1.0),
        Action("finish", {"w": "Worker"}, agents=("w",), preconditions=[Eq(_flag("f1"), True)],
               effects=[Assign(_flag("f2"), True)],
               cost=lambda view, b: 1.0 if b["w"] == "B" else 1.5, duration=1.0),
        Method("Do", "Job", variables={"w": "Worker"},
               subtasks=[Subtask(1, "long", "A"), Subtask(2, "short", "B"), Subtask(3, "finish", "?w", after=(1,))]),
    )
    problem = Problem(d, "relay")
    problem.add("A", "Worker")
    problem.add("B", "Worker")
    for name in ("f0", "f1", "f2"):
        problem.add(name, "Flag")
    problem.set_task("Job")
    cheap = Planner(problem, SearchConfig(social=NO_RULES)).plan().best
    assert cheap.streams()["B"][-1].name == "finish"  # B: short [0,1], waits, finish [10,11]
    assert cheap.cost.total == 3.0
    patient = Planner(problem, SearchConfig(social=SocialRules(wasted_time=0.1, effort_balance=0, intricacy=0))).plan().best
    # B would wait 9 steps (0.9 penalty > 0.5 extra cost): A finishes instead
    assert patient.streams()["A"][-1].name == "finish"
    assert patient.cost.total == pytest.approx(3.5)
    assert patient.cost.rules["wasted_time"].raw == 0.0


def _flag(name: str):
    from planner.lang import Attr

    return Attr(name, "up")


def test_undesirable_sequence_changes_the_winner():
    problem = workshop_problem(TWO_PARTS, CHEAP_AND_DEAR)
    rules = SocialRules(wasted_time=0, effort_balance=0, intricacy=0,
                        undesirable=[UndesirableSequence(("make", "make"), weight=1.0)])
    best = Planner(problem, SearchConfig(social=rules)).plan().best
    # A twice in a row costs 2.0 + 1.0; split 2.25 -> split
    assert sorted(a.agents[0] for a in best.actions) == ["A", "B"]
    assert best.cost.rules["avoid:make>make"].raw == 0.0


def test_monotone_rule_with_inconsistent_step_is_reported():
    class Broken(SocialRule):
        name = "broken"
        monotone = True

        def step(self, context):
            return 1.0

        def final(self, plan):
            return 0.0

    with pytest.raises(DomainError, match=r"'broken' is declared monotone but its step\(\) increments add up to"):
        Planner(delivery_problem(), SearchConfig(social=[Broken(1.0)])).plan()


def test_pluggable_non_monotone_rule_is_scored_on_complete_plans():
    class PreferR2(SocialRule):
        """Penalise every action of r1."""

        name = "prefer_r2"

        def final(self, plan):
            return float(len(plan.streams()["r1"]))

    result = Planner(delivery_problem(), SearchConfig(social=[PreferR2(20.0)])).plan()
    assert all(a.agents == ("r2",) for a in result.best.actions)
    assert result.best.cost.rules["prefer_r2"].raw == 0.0


def _key_domain() -> Problem:
    d = Domain("keys")
    d.entity_type("Agent", agent=True)
    d.entity_type("Key", made=dynamic("bool", default=False), used=dynamic("bool", default=False))
    d.add(
        Task("Open", {"a": "Agent"}),
        Action("use_key", {"a": "Agent"}, agents=("a",), preconditions=[Eq(_key("made"), True)],
               effects=[Assign(_key("used"), True)]),
        Action("make_key", {"a": "Agent"}, agents=("a",), effects=[Assign(_key("made"), True)]),
        Method("Unordered", "Open", subtasks=[Subtask(1, "use_key", "?a"), Subtask(2, "make_key", "?a")]),
    )
    problem = Problem(d, "keys")
    problem.add("ann", "Agent")
    problem.add("key", "Key")
    problem.set_task("Open", "ann")
    return problem


def _key(attribute: str):
    from planner.lang import Attr

    return Attr("key", attribute)


def test_leftmost_interleaving_fails_where_any_interleaving_succeeds():
    problem = _key_domain()
    with pytest.raises(NoPlanFoundError) as caught:
        Planner(problem, SearchConfig(interleaving="leftmost")).plan()
    message = str(caught.value)
    assert "deepest failing action: use_key(ann)" in message
    assert "key.made == True (is False)" in message
    assert type(caught.value) is NoPlanFoundError
    plan = Planner(problem, SearchConfig(interleaving="any")).plan().best
    assert [a.name for a in plan.actions] == ["make_key", "use_key"]
    assert validate_plan(problem, plan) == []


def test_method_with_no_applicable_decomposition_names_the_unmet_preconditions():
    d = Domain("gate")
    d.entity_type("Agent", agent=True, badge=static("bool", default=False))
    d.add(
        Task("Enter", {"a": "Agent"}),
        Action("walk_in", {"a": "Agent"}, agents=("a",)),
        Method("WithBadge", "Enter", preconditions=[Eq("?a.badge", True)], subtasks=[Subtask(1, "walk_in", "?a")]),
    )
    problem = Problem(d, "gate")
    problem.add("bob", "Agent")
    problem.set_task("Enter", "bob")
    with pytest.raises(NoApplicableDecompositionError) as caught:
        Planner(problem).plan()
    error = caught.value
    assert error.failure.task == "Enter(bob)"
    assert error.failure.attempts[0].option == "WithBadge(?a=bob)"
    assert error.failure.attempts[0].unmet == ("bob.badge == True (is False)",)
    assert "deepest failing compound task: Enter(bob)" in str(error)


def test_joint_action_occupies_every_participants_stream():
    d = Domain("lift")
    d.entity_type("Agent", agent=True, busy_until=dynamic("number", default=0))
    d.entity_type("Box", lifted=dynamic("bool", default=False))
    d.add(
        Task("Job", {}),
        Action("warm_up", {"a": "Agent"}, agents=("a",), duration=lambda v, b: 3.0 if b["a"] == "x" else 1.0),
        Action("lift", {"a": "Agent", "b": "Agent"}, agents=("a", "b"), effects=[Assign(_box(), True)], duration=2.0),
        Method("Together", "Job", subtasks=[
            Subtask(1, "warm_up", "x"), Subtask(2, "warm_up", "y"), Subtask(3, "lift", "x", "y", after=(1, 2))]),
    )
    problem = Problem(d, "lift")
    problem.add("x", "Agent")
    problem.add("y", "Agent")
    problem.add("box", "Box")
    problem.set_task("Job")
    plan = Planner(problem, SearchConfig(social=SocialRules(wasted_time=1.0, effort_balance=0, intricacy=0))).plan().best
    lift = next(a for a in plan.actions if a.name == "lift")
    assert (lift.start, lift.end) == (3.0, 5.0)  # waits for the slower warm-up
    assert lift in plan.streams()["x"] and lift in plan.streams()["y"]
    assert plan.cost.rules["wasted_time"].raw == 2.0  # y waited from 1 to 3


def _box():
    from planner.lang import Attr

    return Attr("box", "lifted")


def test_symmetry_pruning_keeps_the_optimum_and_saves_nodes():
    parts = [(f"p{i}", {}) for i in range(4)]
    workers = [(f"w{i}", {"rate": 1.0}) for i in range(3)]
    rules = SocialRules(wasted_time=0, effort_balance=1.0, intricacy=0)

    def run(symmetry: bool):
        problem = workshop_problem(parts, workers)
        problem.declare_interchangeable([("w0",), ("w1",), ("w2",)])
        return Planner(problem, SearchConfig(social=rules, symmetry_pruning=symmetry)).plan()

    pruned, full = run(True), run(False)
    assert pruned.optimal and full.optimal
    assert pruned.best.cost.total == pytest.approx(full.best.cost.total)
    assert pruned.stats.symmetric_skipped > 0
    assert pruned.stats.nodes_expanded < full.stats.nodes_expanded


def test_time_limit_is_honoured():
    parts = [(f"p{i}", {}) for i in range(9)]
    workers = [(f"w{i}", {"rate": 1.0 + i / 10}) for i in range(4)]
    problem = workshop_problem(parts, workers)
    result = Planner(problem, SearchConfig(social=SocialRules(effort_balance=1.0), time_limit_s=0.05)).plan()
    assert result.stats.limit_reached == "time"
    assert result.stats.seconds < 1.0
    assert validate_plan(problem, result.best) == []


def test_memoised_partial_bounds_match_the_rules(hut5_problem):
    # The search memoises the non-monotone rules' partial bounds per (action counts, remaining
    # entries); every memo entry must be what the rules compute for that key.
    from planner.hut import hut_social_rules

    planner = Planner(hut5_problem, SearchConfig(social=hut_social_rules(), max_nodes=3000))
    planner.plan()
    assert planner._partial_memo
    for (counts, remaining), extra in planner._partial_memo.items():
        expected = sum(rule.weight * rule.partial_bound(list(counts), remaining) for rule in planner.partial_rules)
        assert extra == pytest.approx(expected)
    assert any(extra > 0 for extra in planner._partial_memo.values())
