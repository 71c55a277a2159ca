"""Shared fixtures of the planner tests: the 5-aircraft HUT problem of mission scenario 0 (the
mission suite's seeded scenario at its start, through ``hut_mj.mission.world``) and its plan."""

from __future__ import annotations

import pytest

from planner.hut import build_problem, hut_social_rules
from planner.search import Planner, SearchConfig


@pytest.fixture(scope="session")
def hut5_world():
    """The planner's world of mission scenario 0 at its start."""
    from hut_mj.mission.world import build_world, initial_snapshot

    return build_world(initial_snapshot(0))


@pytest.fixture(scope="session")
def hut5_problem(hut5_world):
    """The 5-aircraft HUT problem of mission scenario 0."""
    return build_problem(hut5_world)


@pytest.fixture(scope="session")
def hut5_result(hut5_problem):
    """The 5-aircraft HUT mission planned with the full objective (proved optimal), 2 best."""
    return Planner(hut5_problem, SearchConfig(social=hut_social_rules(), k_best=2)).plan()
