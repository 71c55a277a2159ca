"""The GTPyhop translation searches exactly our decomposition."""

from __future__ import annotations

import pytest

from hut_mj.mission.plan_cli import problem_for
from planner.search import Planner, SearchConfig
from planner.social import SocialRules
from planner_domains import delivery_problem, workshop_problem

pytest.importorskip("gtpyhop")

from planner.gtpyhop_bridge import solve_with_gtpyhop  # noqa: E402

FIRST = SearchConfig(social=SocialRules.none(), optimise=False, max_nodes=None)


def _ours(problem):
    result = Planner(problem, FIRST).plan()
    return [(a.name, *a.args) for a in result.best.actions], result.stats.nodes_expanded


@pytest.mark.parametrize("size", [5, 10])
def test_gtpyhop_finds_our_first_plan_on_the_hut_domain(size):
    problem = problem_for(0, size)
    ours, nodes = _ours(problem)
    reference = solve_with_gtpyhop(problem)
    assert reference.plan == ours
    assert reference.nodes == nodes  # the same tasks processed, one for one
    assert reference.seconds > 0


def test_gtpyhop_on_small_domains_with_backtracking():
    problem = delivery_problem()
    ours, _ = _ours(problem)
    assert solve_with_gtpyhop(problem).plan == ours
    parts = [("p1", {}), ("p2", {"needs": "p1"})]
    workshop = workshop_problem(parts, [("A", {"rate": 1.0}), ("B", {"rate": 2.0})])
    ours, _ = _ours(workshop)
    assert solve_with_gtpyhop(workshop).plan == ours


def test_gtpyhop_reports_no_plan_like_we_do():
    from planner.hut import hut_ia_table
    from planner.ia import Colour
    import dataclasses

    table = hut_ia_table()
    strike = table.subtask("strike")
    for kind in ("MAV", "UAV_ZD"):
        strike.cells[kind] = dataclasses.replace(strike.cells[kind], performer=Colour.RED)
    from hut_mj.mission.world import build_world, initial_snapshot
    from planner.hut import build_problem

    problem = build_problem(build_world(initial_snapshot(0)), ia_table=table)
    assert solve_with_gtpyhop(problem).plan is None
