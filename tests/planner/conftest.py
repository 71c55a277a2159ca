"""Shared fixtures of the planner tests: the paper's 5-aircraft HUT problem and its plan."""

from __future__ import annotations

import pytest

from planner.hut import HUTScenario, build_problem, hut_social_rules
from planner.search import Planner, SearchConfig


@pytest.fixture(scope="session")
def hut5_problem():
    """The paper's 5-aircraft HUT problem."""
    return build_problem(HUTScenario(5))


@pytest.fixture(scope="session")
def hut5_result(hut5_problem):
    """The 5-aircraft HUT mission planned with the full objective (proved optimal), 2 best."""
    return Planner(hut5_problem, SearchConfig(social=hut_social_rules(), k_best=2)).plan()
