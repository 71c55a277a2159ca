"""The one policy registry (``control.registry``), its entry point (``hut_mj.policies``) and the
observation contract the suites and the controllers share (``control.observations``)."""

import subprocess
import sys

import numpy as np
import pytest

from control import registry
from control.followers import Greedy
from control.observations import flocking as flocking_contract
from control.observations import pathplan as pathplan_contract
from hut_mj import policies
from hut_mj.suite import flocking, pathplan


def test_every_user_facing_name_is_registered():
    assert policies.names("flocking") == ["random", "heuristic", "cacer", "ddpg", "greedy",
                                          "imitation", "mpc"]
    assert policies.names("pathplan") == ["random", "heuristic", "astar", "d3qn", "straight"]
    assert policies.names("mission") == ["random", "heuristic"]
    assert policies.follower_names() == ["cacer", "ddpg", "greedy", "imitation", "mpc"]
    assert registry.suffixes("flocking") == (".pt",) and registry.suffixes("pathplan") == (".pt",)


def test_importing_the_entry_point_loads_no_torch():
    code = "import sys, hut_mj.policies; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_a_registered_follower_is_found_everywhere(monkeypatch):
    monkeypatch.setattr(registry, "_ENTRIES", dict(registry._ENTRIES))
    registry.register("cautious", lambda **options: Greedy(speeds=(0.0,), **options),
                      domain="flocking", summary="greedy at the leader's speed")
    assert "cautious" in policies.follower_names() and "cautious" in policies.names("flocking")
    assert isinstance(policies.resolve("cautious"), Greedy)
    assert isinstance(policies.make("cautious", "flocking", rolls_deg=(0,)), Greedy)
    from hut_mj.mission.steer import Formation

    assert isinstance(Formation("cautious").follower, Greedy)


def test_registry_errors():
    with pytest.raises(registry.UnknownPolicyError, match="available: astar, d3qn, straight"):
        registry.make("dijkstra", "pathplan", kind=registry.AGENT)
    with pytest.raises(ValueError, match="ends like a flocking policy file"):
        registry.register("mine.pt", Greedy, domain="flocking")
    with pytest.raises(ValueError, match="without ':'"):
        registry.register("a:b", Greedy, domain="flocking")
    with pytest.raises(ValueError, match="kind"):
        registry.register("x", Greedy, domain="flocking", kind="oracle")
    with pytest.raises(ValueError, match="takes no keyword arguments"):
        registry.make("control.followers:Greedy", "flocking", dt=1.0)
    with pytest.raises(ValueError, match="unknown policy 'dijkstra' for pathplan; choose one of "
                                         "random, heuristic, astar, d3qn, straight"):
        policies.make("dijkstra", "pathplan")
    with pytest.raises(ValueError, match="unknown follower 'random'"):
        policies.resolve("random")  # scripted policies are not followers


def test_scripted_policies_come_from_the_environment():
    spec = pathplan.PathPlan().action_spec()
    act = policies.make("random", "pathplan", spec, seed=3)
    again = policies.make("random", "pathplan", spec, seed=3)
    assert [act({}) for _ in range(5)] == [again({}) for _ in range(5)]
    assert registry.lookup("heuristic", "mission").kind == registry.SCRIPTED


def test_the_suites_and_the_controllers_share_one_observation_contract():
    assert flocking.RING is flocking_contract.RING
    assert flocking.MAX_ROLL == flocking_contract.MAX_ROLL
    assert flocking.HEADING_WEIGHT == flocking_contract.HEADING_WEIGHT
    assert flocking.Flocking.decision_interval == flocking_contract.DECISION_INTERVAL
    assert flocking.Flocking().speed_band == flocking_contract.speed_band()
    core = flocking.Flocking(followers=2)
    assert core.observation_spec()["state"].shape == (2 * flocking_contract.STATE_SIZE,)
    assert pathplan.ROLLS is pathplan_contract.ROLLS
    assert (pathplan.FRAMES, pathplan.MAP_SIZE) == (pathplan_contract.FRAMES,
                                                   pathplan_contract.MAP_SIZE)
    assert (pathplan.RADAR_REWARD, pathplan.SAM_REWARD, pathplan.ARRIVAL_REWARD) == (-2.0, -4.0,
                                                                                    10.0)
    assert pathplan.PathPlan.decision_interval == pathplan_contract.DECISION_INTERVAL
    spec = pathplan.PathPlan().observation_spec()
    assert spec["state"].shape == (pathplan_contract.STATE_SIZE,)
    assert spec["situation"].shape == (84, 84, 3 * pathplan_contract.FRAMES)
    np.testing.assert_allclose(np.degrees(pathplan.ROLLS), [-15.0, 0.0, 15.0])
