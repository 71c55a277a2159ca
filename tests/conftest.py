"""Shared fixtures: compiled airframes (loading hut_mj builds and registers the plugin)."""

import pytest

import hut_mj


@pytest.fixture(scope="session", params=hut_mj.AIRFRAMES)
def airframe(request):
    """(model, aircraft) of each airframe in turn."""
    model = hut_mj.load_airframe(request.param)
    return model, hut_mj.find_aircraft(model)


@pytest.fixture(scope="session")
def team():
    """The paper's five-aircraft scene."""
    return hut_mj.build_scene()


