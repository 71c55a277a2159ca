"""dm_control-style invariants over every suite task, the batch equal to the single env, and
gymnasium views."""

import math
import warnings

import gymnasium
import numpy as np
import pytest
from dm_env import specs
from gymnasium.utils.env_checker import check_env

import hut_mj.suite.gym as hut_gym
from hut_mj import suite
from hut_mj.suite.batched import LAST, BatchedEnv

TASKS = suite.ALL_TASKS


def sample(spec, random):
    if isinstance(spec, specs.DiscreteArray):
        return random.randint(spec.num_values)
    return random.uniform(spec.minimum, spec.maximum)


def rollout(domain, task, seed, steps, action_seed=0):
    env = suite.load(domain, task, task_kwargs={"random": seed})
    random = np.random.RandomState(action_seed)
    out = [env.reset()]
    for _ in range(steps):
        out.append(env.step(sample(env.action_spec(), random)))
    return out


@pytest.mark.parametrize("domain, task", TASKS)
def test_same_seed_same_episode(domain, task):
    a, b = rollout(domain, task, 3, 4), rollout(domain, task, 3, 4)
    for x, y in zip(a, b):
        assert x.reward == y.reward
        for key in x.observation:
            assert np.array_equal(x.observation[key], y.observation[key])


@pytest.mark.parametrize("domain, task", TASKS)
def test_initial_state_is_randomised(domain, task):
    a = suite.load(domain, task, task_kwargs={"random": 1}).reset().observation
    b = suite.load(domain, task, task_kwargs={"random": 2}).reset().observation
    assert any(not np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("domain, task", TASKS)
def test_specs_are_respected_and_observations_do_not_alias_physics(domain, task):
    env = suite.load(domain, task, task_kwargs={"random": 0})
    obs_spec = env.observation_spec()
    random = np.random.RandomState(0)
    step = env.reset()
    for _ in range(3):
        for key, spec in obs_spec.items():
            value = step.observation[key]
            assert value.shape == spec.shape and value.dtype == spec.dtype, key
            assert np.isfinite(value.astype(float)).all(), key
        before = {k: v.copy() for k, v in step.observation.items()}
        env.physics.data.qpos[:3] += 1000.0  # observations must be copies, not views
        for key in before:
            assert np.array_equal(before[key], step.observation[key])
        env.physics.data.qpos[:3] -= 1000.0
        step = env.step(sample(env.action_spec(), random))
        assert np.isfinite(step.reward)


@pytest.mark.parametrize("domain, task", TASKS)
def test_non_finite_action_is_rejected(domain, task):
    env = suite.load(domain, task, task_kwargs={"random": 0})
    env.reset()
    spec = env.action_spec()
    bad = np.full(spec.shape, np.nan) if spec.shape else np.nan
    with pytest.raises(ValueError, match="non-finite action"):
        env.step(bad)


@pytest.mark.parametrize("domain, task", [t for t in TASKS
                                          if not isinstance(suite.load(*t).action_spec(),
                                                            specs.DiscreteArray)])
def test_out_of_bounds_action_is_clipped_and_said_once(domain, task):
    env = suite.load(domain, task, task_kwargs={"random": 0})
    env.reset()
    spec = env.action_spec()
    high = np.broadcast_to(spec.maximum, spec.shape)
    over = np.broadcast_to(spec.minimum, spec.shape).astype(float).copy()
    over[0] = high[0] + 1.0
    with pytest.warns(suite.core.ActionClippedWarning,
                      match=rf"action element \[0\] of copy 0 is {over[0]:.6g}, outside the "
                            rf"action spec's \[.*, {high[0]:.6g}\], and was clipped") as said:
        env.step(over)
    assert len(said) == 1 and said[0].filename == __file__  # points at the caller's step
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.step(over)  # said once per environment
    batch = BatchedEnv(domain, task, num_envs=2, seed=0)
    batch.reset()
    with pytest.warns(suite.core.ActionClippedWarning, match="of copy 1 is") as said:
        batch.step(np.stack([np.broadcast_to(spec.minimum, spec.shape), over]))
    assert said[0].filename == __file__


def test_unknown_names_list_the_valid_ones():
    with pytest.raises(ValueError, match="flocking, pathplan, mission"):
        suite.load("swarm", "follow")
    with pytest.raises(ValueError, match="follow, heading30, heading60, heading90"):
        suite.load("flocking", "chase")


def test_time_limit_ends_the_episode():
    env = suite.load("flocking", "follow", task_kwargs={"random": 0, "time_limit": 3.0})
    steps = rollout_until_last(env)
    assert steps == 6  # 3 s / 0.5 s decisions
    assert env.control_timestep() == pytest.approx(0.5)


def rollout_until_last(env):
    step, n = env.reset(), 0
    while not step.last():
        step = env.step(np.array([0.0, 36.0]))
        n += 1
    return n


@pytest.mark.parametrize("domain, task, kwargs, steps", [
    ("flocking", "heading60", {"time_limit": 4.0}, 20),  # crosses two resets
    ("pathplan", "navigate", {}, 8),
    ("mission", "hut", {}, 40),  # rounding differences between batch sizes show after ~10
])
def test_batch_equals_single_environments_exactly(domain, task, kwargs, steps):
    seeds = [11, 12, 13]
    batch = BatchedEnv(domain, task, len(seeds), seeds=seeds, task_kwargs=kwargs, nthread=2)
    singles = [suite.load(domain, task, task_kwargs={"random": s, **kwargs}) for s in seeds]
    first = batch.reset()
    for i, env in enumerate(singles):
        obs = env.reset().observation
        for key in obs:
            assert np.array_equal(obs[key], first.observation[key][i])
    random = np.random.RandomState(5)
    spec = batch.action_spec()
    for _ in range(steps):
        actions = np.array([sample(spec, random) for _ in seeds])
        out = batch.step(actions)
        for i, env in enumerate(singles):
            step = env.step(actions[i])
            observed = out.final_observation if out.step_type[i] == LAST else out.observation
            assert step.reward == out.reward[i]
            assert step.last() == (out.step_type[i] == LAST)
            for key in step.observation:
                assert np.array_equal(step.observation[key], observed[key][i]), key
            if step.last():  # the single env restarts on its next step; the batch already did
                restart = env.step(actions[i])
                assert restart.first()
                for key in restart.observation:
                    assert np.array_equal(restart.observation[key], out.observation[key][i])


@pytest.mark.parametrize("domain, task", TASKS)
def test_gymnasium_env_passes_the_checker(domain, task):
    env = gymnasium.make(hut_gym.env_id(domain, task))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)


def test_gymnasium_vector_env_over_the_batch():
    venv = gymnasium.make_vec("hut_mj/Flocking-follow-v0", num_envs=4,
                              vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=0)
    assert obs["state"].shape == (4, 9)
    for _ in range(3):
        obs, reward, terminated, truncated, _ = venv.step(venv.action_space.sample())
    assert reward.shape == (4,) and obs["state"].dtype == np.float64
    assert venv.single_action_space.shape == (2,)


def test_flocking_reward_is_the_ring_distance():
    env = suite.load("flocking", "follow", task_kwargs={"random": 4})
    step = env.reset()
    step = env.step(np.array([0.0, 36.0]))
    forward, left, heading_diff = step.observation["state"][:3]
    distance = math.hypot(forward, left)
    outside = max(distance - 60.0, 30.0 - distance, 0.0)
    assert step.reward == pytest.approx(-outside / 60.0 - 0.1 * abs(heading_diff) / math.pi,
                                        abs=1e-9)


def test_pathplan_rewards_and_shoot_down_are_seeded():
    outcomes = []
    for _ in range(2):
        env = suite.load("pathplan", "navigate", task_kwargs={"random": 0})
        step, total, n = env.reset(), 0.0, 0
        while not step.last():
            step = env.step(1)  # straight on, through the threats
            total += step.reward
            n += 1
        outcomes.append((n, total, step.discount))
    assert outcomes[0] == outcomes[1]
    n, total, discount = outcomes[0]
    assert total < 0 and total % 2 == 0  # -2 / -4 per decision in coverage


def test_mission_weapons_and_counters():
    env = suite.load("mission", "hut", task_kwargs={"random": 0})
    step = env.reset()
    missiles = step.observation["aircraft"][:, 7]
    assert missiles.tolist() == [2, 0, 2, 0, 2]
    action = np.zeros(20)
    action[1::4], action[2::4], action[3::4] = 36.0, 500.0, -1
    action[3] = 0  # the MAV fires at target 0, out of range: a wasted missile
    step = env.step(action)
    assert step.observation["aircraft"][0, 7] == 1
    assert step.observation["units"][0, 4] == 0  # no hit from 5+ km away
