"""The MPC follower (control/mpc.py): keeps the flock, limits, batching, fallback, determinism."""

import math

import numpy as np
import pytest

from control import mpc, reduced
from control.mpc import MPCFollower
from hut_mj import suite
from hut_mj.suite import flocking
from hut_mj.suite.batched import BatchedEnv

SPEED_BAND = (19.0, 40.0)


def run_episode(policy, task="heading30", seed=0, time_limit=40.0, followers=1):
    """Mean reward, per-decision ring errors (m) and the actions of one episode."""
    env = suite.load("flocking", task, task_kwargs={"random": seed, "time_limit": time_limit,
                                                   "followers": followers})
    if hasattr(policy, "reset"):
        policy.reset()
    step, rewards, errors, actions, observations = env.reset(), [], [], [], []
    while not step.last():
        observations.append(np.array(step.observation["state"]))
        action = policy(step.observation)
        actions.append(np.array(action))
        step = env.step(action)
        rewards.append(step.reward)
        errors.append(step.observation["state"].reshape(-1, 9)[:, 7])
    return np.mean(rewards), np.array(errors), np.array(actions), observations


def cruise(observation):
    """Zero roll at the leader's speed: the do-nothing reference."""
    state = observation["state"].reshape(-1, 9)
    return np.column_stack([np.zeros(len(state)), state[:, 6]]).ravel()


@pytest.fixture(scope="module")
def episode():
    follower = MPCFollower()
    return follower, run_episode(follower)


def test_exact_step_matches_a_fine_integration():
    params = reduced.load_params("uav_z")
    step = mpc.exact_step(params, 0.5)
    rng = np.random.default_rng(3)
    for _ in range(10):
        x0 = np.array([0, 0, 0, rng.uniform(-0.5, 0.5), rng.uniform(-1, 1), rng.uniform(20, 38)])
        inputs = np.column_stack([rng.uniform(-0.52, 0.52, 8), rng.uniform(19, 40, 8)])
        fine = reduced.simulate(params, x0, np.repeat(inputs, 50, axis=0), 0.01)[::50]
        x = x0
        for k, u in enumerate(inputs):
            x = np.asarray(step(x, u)).ravel()
            assert np.hypot(*(x[:2] - fine[k + 1, :2])) < 0.5          # m, over 4 s
            assert abs(x[2] - fine[k + 1, 2]) < 5e-3
            assert np.allclose(x[3:], fine[k + 1, 3:], atol=1e-3)


def test_keeps_the_flock(episode):
    follower, (reward, errors, _, _) = episode
    zero, _, _, _ = run_episode(cruise)
    assert follower.failures == 0
    assert reward > -0.3 and reward > zero + 1.0, (reward, zero)
    second_half = np.abs(errors[len(errors) // 2:, 0])
    assert np.mean(second_half <= 5.0) >= 0.9          # inside or within 5 m of the ring
    assert second_half.max() < 20.0


def test_respects_input_and_rate_limits(episode):
    follower, (_, _, actions, observations) = episode
    roll, speed = actions[:, 0], actions[:, 1]
    assert np.all(np.abs(roll) <= flocking.MAX_ROLL + 1e-12)
    assert np.all((speed >= SPEED_BAND[0] - 1e-12) & (speed <= SPEED_BAND[1] + 1e-12))
    first = observations[0]
    previous = np.vstack([[first[3], first[4]], actions[:-1]])
    steps = np.abs(actions - previous)
    assert np.all(steps[:, 0] <= follower.config.roll_step + 1e-12)
    assert np.all(steps[:, 1] <= follower.config.speed_step + 1e-12)
    assert steps[:, 0].max() > 0.5 * follower.config.roll_step   # the limits are used


def test_batched_and_two_followers_match_single_copies():
    env = BatchedEnv("flocking", "heading60", 3, seeds=[0, 1, 2],
                     task_kwargs={"followers": 2, "time_limit": 6.0})
    batched = MPCFollower()
    singles = [MPCFollower() for _ in range(3)]
    step = env.reset()
    for _ in range(8):
        state = step.observation["state"]
        assert state.shape == (3, 18)
        action = batched({"state": state})
        assert action.shape == (3, 4)
        single = np.stack([f({"state": s}) for f, s in zip(singles, state)])
        np.testing.assert_allclose(action, single, rtol=0, atol=1e-9)
        pairs = action.reshape(3, 2, 2)
        assert np.all(np.abs(pairs[..., 0]) <= flocking.MAX_ROLL + 1e-12)
        step = env.step(action)
    assert batched.failures == 0


def test_two_followers_keep_the_flock():
    follower = MPCFollower()
    reward, errors, actions, _ = run_episode(follower, seed=1, time_limit=30.0, followers=2)
    zero, _, _, _ = run_episode(cruise, seed=1, time_limit=30.0, followers=2)
    assert actions.shape[1] == 4 and follower.failures == 0
    assert reward > zero + 0.5, (reward, zero)
    assert np.all(np.abs(errors[-10:]) < 15.0)          # both followers at the ring at the end


def test_deterministic(episode):
    _, (_, _, actions, observations) = episode
    follower = MPCFollower()
    again = np.array([follower({"state": o}) for o in observations])
    np.testing.assert_array_equal(again, actions)


def _observation():
    # leader 120 m ahead, 40 m left, same heading; follower level at 25 m/s, leader 36 m/s
    return {"state": np.array([120.0, 40.0, 0.0, 0.0, 25.0, 0.0, 36.0, 66.5, 0.0])}


def test_fallback_on_exception_and_nan(monkeypatch):
    follower = MPCFollower()
    good = follower(_observation())                     # one good solve gives a plan
    plan = follower._plan[0].copy()
    assert follower.failures == 0 and np.all(np.isfinite(plan))

    def broken(**_):
        raise RuntimeError("solver crashed")
    monkeypatch.setattr(follower, "solver", broken)
    first = follower(_observation())
    assert follower.failures == 1
    expected = np.clip(plan, good - [follower.config.roll_step, follower.config.speed_step],
                       good + [follower.config.roll_step, follower.config.speed_step])
    np.testing.assert_allclose(first, expected)         # the previous solution's next input
    second = follower(_observation())                   # no plan left: roll 0, leader speed
    assert follower.failures == 2
    assert second[0] == pytest.approx(np.clip(0.0, first[0] - follower.config.roll_step,
                                              first[0] + follower.config.roll_step))
    assert second[1] == pytest.approx(min(36.0, first[1] + follower.config.speed_step))

    class NaNSolver:
        def __call__(self, **kwargs):
            n = len(kwargs["x0"])
            return {"x": np.full(n, np.nan), "lam_x": np.zeros(n),
                    "lam_g": np.zeros(len(kwargs["lbg"]))}

        def stats(self):
            return {"success": True}
    monkeypatch.setattr(follower, "solver", NaNSolver())
    third = follower(_observation())
    assert follower.failures == 3 and np.all(np.isfinite(third))
    batch = follower({"state": np.tile(_observation()["state"], (2, 2))})
    assert batch.shape == (2, 4) and np.all(np.isfinite(batch)) and follower.failures == 7


def test_fallback_when_not_converged():
    follower = MPCFollower(solver_options={"fatrop": {"max_iter": 1}})
    action = follower(_observation())
    assert follower.failures == 1
    # no plan yet: roll 0 at the leader's speed, rate limited from the measured speed 25 m/s
    np.testing.assert_allclose(action, [0.0, 25.0 + follower.config.speed_step])
    bad = dict(_observation())
    bad["state"] = bad["state"].copy()
    bad["state"][0] = np.nan
    out = MPCFollower()(bad)                            # a non-finite observation never raises
    assert np.all(np.isfinite(out))


def test_reset_clears_warm_starts():
    follower = MPCFollower()
    first = follower(_observation())
    follower(_observation())
    follower.reset()
    assert follower._command is None and follower.solve_times == []
    np.testing.assert_array_equal(follower(_observation()), first)


@pytest.mark.parametrize("solver", ["ipopt", "sqp"])
def test_other_solvers_agree(solver):
    fast, other = MPCFollower(), MPCFollower(solver=solver)
    a, b = fast(_observation()), other(_observation())
    assert other.failures == 0
    np.testing.assert_allclose(a, b, atol=1e-3)


def test_short_horizon():
    follower = MPCFollower(horizon=1)
    for _ in range(3):
        action = follower(_observation())
    assert follower.failures == 0 and action.shape == (2,)


def test_bad_arguments():
    with pytest.raises(ValueError, match="solver must be one of"):
        MPCFollower(solver="snopt")
    with pytest.raises(ValueError, match="unknown weights"):
        MPCFollower(weights={"ring": 1.0, "colour": 2.0})
    with pytest.raises(ValueError, match="horizon"):
        MPCFollower(horizon=0)


def test_bench_mpc_reports_both_solvers():
    from hut_mj import bench

    result = bench.mpc(episodes=1, seed=0)
    assert set(result["solvers"]) == {"fatrop", "ipopt"}
    for row in result["solvers"].values():
        assert row["solves"] == result["decisions"] == 120
        assert 0 < row["median_ms"] <= row["p95_ms"] <= row["max_ms"]
        assert math.isfinite(row["episode_reward"])
    text = bench.format_mpc(result)
    assert "fatrop" in text and "ipopt" in text and "median" in text


def test_keeps_the_flock_on_the_formerly_lost_episode():
    """heading30 seed 5: the 4 s horizon alone sat at roll -30 deg, 19 m/s while the leader
    flew away (mean reward -7.3); the coarse 8 s tail makes a far leader pull."""
    follower = MPCFollower()
    reward, errors, _, _ = run_episode(follower, task="heading30", seed=5, time_limit=60.0)
    assert follower.failures == 0
    assert reward > -1.0
    assert errors[-20:].max() < 5.0                    # m outside the ring at the end


def test_tail_stages_extend_the_horizon():
    assert MPCFollower().problem.n == 12
    assert MPCFollower(tail_stages=0).problem.n == 8
    follower = MPCFollower(tail_stages=0)
    assert follower.failures == 0 and np.all(np.isfinite(follower(_observation())))
