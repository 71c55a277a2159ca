"""Social rules scored on a hand-built plan, and their configuration."""

from __future__ import annotations

import math

import pytest

from planner.errors import DomainError
from planner.plan import CausalLink, Plan, PlannedAction
from planner.social import (
    EffortBalance,
    Intricacy,
    Makespan,
    SocialRules,
    StepContext,
    UndesirableSequence,
    WastedTime,
    score_plan,
)


def _plan() -> Plan:
    actions = [
        PlannedAction(0, "go", ("a",), ("a",), 0.0, 2.0, 1.0),
        PlannedAction(1, "go", ("b",), ("b",), 0.0, 1.0, 1.0),
        PlannedAction(2, "work", ("a",), ("a",), 2.0, 3.0, 2.0),
        PlannedAction(3, "go", ("b",), ("b",), 4.0, 5.0, 1.0),  # b waited 3 steps
        PlannedAction(4, "go", ("b",), ("b",), 5.0, 6.0, 1.0),
        PlannedAction(5, "lift", ("a", "b"), ("a", "b"), 7.0, 8.0, 3.0),  # a waited 4, b 1
    ]
    links = [
        CausalLink(0, 2, ("a.at",), False),
        CausalLink(2, 3, ("job.done",), True),
        CausalLink(4, 5, ("b.at",), False),
    ]
    return Plan(actions=actions, links=links, tree={}, root=-1, agents=("a", "b", "c"))


def test_built_in_rules_on_a_known_plan():
    plan = _plan()
    assert WastedTime(1.0).final(plan) == pytest.approx(3.0 + 4.0 + 1.0)
    counts = [3, 4, 0]  # lift counts for a and b; c is idle
    mean = sum(counts) / 3
    assert EffortBalance(1.0).final(plan) == pytest.approx(math.sqrt(sum((c - mean) ** 2 for c in counts) / 3))
    assert Intricacy(1.0).final(plan) == 1.0
    assert UndesirableSequence(("go", "go", "go"), 1.0).final(plan) == 1.0  # once, in b's stream
    assert Makespan(1.0).final(plan) == 8.0  # the joint lift ends last


def test_undesirable_sequences_count_consecutive_occurrences_per_stream():
    plan = _plan()
    assert [a.name for a in plan.streams()["b"]] == ["go", "go", "go", "lift"]
    rule = UndesirableSequence(("go", "go"), 2.5)
    assert rule.final(plan) == 2.0  # positions (1,2) and (2,3) of b
    assert rule.name == "avoid:go>go"
    assert UndesirableSequence(("work", "lift"), 1.0).final(plan) == 1.0  # in a's stream
    heavy = UndesirableSequence((lambda action: action.cost >= 3.0,), 1.0, name="heavy")
    assert heavy.final(plan) == 2.0  # the joint lift counts once in each stream
    assert not heavy.permutation_invariant


def test_step_increments_add_up_to_final_for_monotone_rules():
    plan = _plan()
    rules = [WastedTime(1.0), Intricacy(1.0), UndesirableSequence(("go", "go"), 1.0), Makespan(1.0),
             Makespan(1.0, names=("go",))]
    totals = [0.0] * len(rules)
    previous = {agent: () for agent in plan.agents}
    free = {agent: None for agent in plan.agents}
    for action in sorted(plan.actions, key=lambda a: (a.start, a.index)):
        gaps = {agent: (action.start - free[agent]) if free[agent] is not None else 0.0 for agent in action.agents}
        context = StepContext(action, {agent: previous[agent] for agent in action.agents}, gaps,
                              tuple(link for link in plan.links if link.consumer == action.index))
        for i, rule in enumerate(rules):
            context.penalty = totals[i]  # as the search does: the rule's own penalty so far
            step = rule.step(context)
            assert step >= 0.0
            totals[i] += step
        for agent in action.agents:
            previous[agent] = previous[agent] + (action,)
            free[agent] = action.end
    assert totals == [rule.final(plan) for rule in rules]
    assert totals[-1] == 6.0 and rules[-1].name == "makespan:go"  # the last "go" ends at 6


def test_breakdown_reports_raw_weight_and_total():
    plan = score_plan(_plan(), SocialRules(wasted_time=0.5, effort_balance=0, intricacy=2.0).rules())
    assert plan.cost.action_cost == 9.0
    assert plan.cost.rules["wasted_time"].weighted == 4.0
    assert plan.cost.rules["intricacy"].weighted == 2.0
    assert "effort_balance" not in plan.cost.rules  # zero weight: rule off
    assert plan.cost.total == 15.0
    assert plan.cost.to_dict()["rules"]["intricacy"] == {"raw": 1.0, "weight": 2.0, "weighted": 2.0}


def test_rule_configuration_errors():
    with pytest.raises(DomainError, match="needs a weight >= 0"):
        WastedTime(-1.0)
    with pytest.raises(DomainError, match="unknown social rule weight"):
        SocialRules().with_weights(wasted=1.0)
    with pytest.raises(DomainError, match="names must be unique"):
        SocialRules(undesirable=[UndesirableSequence(("a",)), UndesirableSequence(("a",))]).rules()
    assert SocialRules.none().rules() == []
    assert SocialRules().with_weights(intricacy=3.0).intricacy == 3.0
    assert [rule.name for rule in SocialRules(makespan=0.5).rules()][-1] == "makespan"
    assert SocialRules().with_weights(makespan=2.0).rules()[-1].weight == 2.0
