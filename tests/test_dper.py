"""CACER-DPER (rl.cacer.CACERDPER): the sum tree and the prioritised memory (rl.replay), the
actor memory's entry and re-test, a tiny training run, and the command line."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import torch

from rl import checkpoint as ckpt
from rl.cacer import CACERDPER
from rl.flocking import DPERConfig, FlockingConfig, flocking_config, transition_fields
from rl.replay import PrioritizedReplayBuffer, SumTree, annealed_beta

SMALL = (64, 64)


def _transitions(n=32, obs=3, act=1, reward=0.0, seed=0):
    g = np.random.default_rng(seed)
    return dict(observation=g.uniform(-1, 1, (n, obs)).astype(np.float32),
                action=g.uniform(-1, 1, (n, act)).astype(np.float32),
                reward=np.full(n, reward, np.float32),
                next_observation=g.uniform(-1, 1, (n, obs)).astype(np.float32),
                done=np.ones(n, np.float32))


def _memory(capacity=8):
    return PrioritizedReplayBuffer(capacity, transition_fields(3, 1))


# ---------------------------------------------------------------- sum tree


def test_sum_tree_samples_in_proportion_to_priority():
    priorities = np.array([1.0, 2.0, 0.0, 4.0, 0.5, 8.0, 3.0, 1.5, 6.0, 2.5])
    tree = SumTree(len(priorities))  # 10 slots: 16 leaves, 6 of them past the capacity
    tree.set(np.arange(len(priorities)), priorities)
    assert tree.total == pytest.approx(priorities.sum())
    random = np.random.default_rng(0)
    draws = np.concatenate([tree.sample(64, random) for _ in range(1000)])
    counts = np.bincount(draws, minlength=tree.leaves)
    assert counts[2] == 0 and counts[len(priorities):].sum() == 0  # priority 0: never
    expected = len(draws) * priorities / priorities.sum()
    used = priorities > 0
    chi2 = float((((counts[:len(priorities)] - expected) ** 2)[used] / expected[used]).sum())
    assert chi2 < 27.9  # chi-square, 8 degrees of freedom: 0.9995 quantile 27.9
    np.testing.assert_allclose(counts[:len(priorities)] / len(draws),
                               priorities / priorities.sum(), atol=0.005)


def test_sum_tree_finds_cumulative_values_and_updates_by_index():
    tree = SumTree(5)
    tree.set([0, 1, 2, 3, 4], [1.0, 2.0, 0.0, 3.0, 4.0])
    # slot j covers [sum before j, that + p_j): 0 [0,1) 1 [1,3) 3 [3,6) 4 [6,10)
    np.testing.assert_array_equal(tree.find([0.0, 0.999, 1.0, 2.999, 3.0, 5.999, 6.0, 9.999, 10.0]),
                                  [0, 0, 1, 1, 3, 3, 4, 4, 4])
    tree.set([3, 1, 3], [9.0, 0.5, 0.25])  # a slot named twice takes its last priority
    np.testing.assert_allclose(tree.get([0, 1, 2, 3, 4]), [1.0, 0.5, 0.0, 0.25, 4.0])
    assert tree.total == pytest.approx(5.75)
    assert tree.nodes[0] == pytest.approx(tree.nodes[1] + tree.nodes[2])
    np.testing.assert_array_equal(tree.find([1.2, 1.5, 1.8]), [1, 3, 4])
    with pytest.raises(ValueError, match=">= 0"):
        tree.set([0], [-1.0])
    with pytest.raises(IndexError):
        tree.set([5], [1.0])


def test_one_slot_tree_and_empty_tree():
    tree = SumTree(1)
    with pytest.raises(ValueError, match="all 0"):
        tree.sample(4, np.random.default_rng(0))
    tree.set([0], [2.0])
    np.testing.assert_array_equal(tree.sample(4, np.random.default_rng(0)), [0, 0, 0, 0])


# ---------------------------------------------------------------- prioritised memory


def test_new_transitions_enter_at_the_largest_priority_so_far():
    memory = _memory()
    slots = memory.add(**_transitions(3))
    np.testing.assert_allclose(memory.tree.get(slots), 1.0)  # nothing given yet: 1
    memory.update(slots, [0.5, 5.0, 2.0])
    assert memory.max_priority == 5.0
    later = memory.add(**_transitions(2, seed=1))
    np.testing.assert_allclose(memory.tree.get(later), 5.0)
    memory.update(later, [0.1, 0.2])
    assert memory.max_priority == 5.0  # the largest ever given, not the largest held
    np.testing.assert_allclose(memory.tree.get(memory.add(**_transitions(1, seed=2))), 5.0)


def test_importance_sampling_weights_formula_and_normalisation():
    memory = _memory()
    slots = memory.add(priority=[1.0, 2.0, 4.0, 8.0], **_transitions(4))
    beta = 0.4
    p = np.array([1.0, 2.0, 4.0, 8.0]) / 15.0
    np.testing.assert_allclose(memory.probabilities(slots), p)
    raw = (4 * p) ** -beta
    np.testing.assert_allclose(memory.weights(slots, beta), raw / raw.max(), rtol=1e-6)
    # normalised by the largest weight in the memory (the least likely transition), not the batch
    np.testing.assert_allclose(memory.weights(slots[2:], beta), (raw / raw.max())[2:], rtol=1e-6)
    assert memory.weights(slots[:1], beta)[0] == pytest.approx(1.0)
    np.testing.assert_allclose(memory.weights(slots, 0.0), 1.0)
    assert memory.weights(slots, 1.0)[3] == pytest.approx(1.0 / 8.0)


def test_beta_is_annealed_from_beta0_to_one():
    assert annealed_beta(0.4, 0.0) == pytest.approx(0.4)
    assert annealed_beta(0.4, 0.5) == pytest.approx(0.7)
    assert annealed_beta(0.4, 1.0) == pytest.approx(1.0)
    assert annealed_beta(0.4, 3.0) == pytest.approx(1.0)
    agent = CACERDPER(DPERConfig(hidden=SMALL, batch_size=8), 3, 1)
    agent.observe(**_transitions(16))
    assert agent.learn(np.random.default_rng(0), 0.0)["beta"] == pytest.approx(0.4)
    assert agent.learn(np.random.default_rng(0), 1.0)["beta"] == pytest.approx(1.0)


def test_memory_is_a_ring_keeps_keys_once_and_refills_removed_slots():
    memory = _memory(capacity=4)
    first = memory.add(**_transitions(3))
    np.testing.assert_array_equal(first, [0, 1, 2])
    memory.add(**_transitions(3, seed=1))  # two overwrite the oldest: keys 0 and 1
    assert len(memory) == 4 and sorted(memory.slot_of) == [2, 3, 4, 5]
    np.testing.assert_array_equal(memory.keys, [4, 5, 2, 3])
    # a key held already keeps its slot and takes the new priority and fields
    fields = _transitions(1, reward=7.0, seed=3)
    slot = memory.add(priority=3.0, key=[2], **fields)
    assert slot[0] == 2 and len(memory) == 4
    assert memory.data["reward"][2] == 7.0 and memory.tree.get(2)[0] == 3.0
    memory.remove([0, 0, 3])
    assert len(memory) == 2 and memory.tree.get([0, 3]).sum() == 0
    again = memory.add(priority=1.0, **_transitions(1, seed=4))
    assert again[0] == 0  # an empty slot first
    draws = memory.sample(256, np.random.default_rng(0))[0]
    assert 3 not in draws  # removed: never sampled


def test_critic_loss_is_importance_weighted_and_priorities_become_the_new_td_errors():
    torch.manual_seed(0)
    config = DPERConfig(hidden=SMALL, batch_size=16, tau=0.0)  # tau 0: V' stays, so d can be redone
    agent = CACERDPER(config, 3, 1)
    agent.observe(**_transitions(32, reward=3.0))
    agent.replay.update(np.arange(32), np.linspace(0.1, 4.0, 32))  # unequal: weights != 1
    index, batch = agent.replay.sample(16, np.random.default_rng(0))  # the batch learn draws
    weight = torch.from_numpy(agent.replay.weights(index, annealed_beta(0.4, 0.25)))
    assert weight.min() < 0.9
    with torch.no_grad():
        target, d = agent.td_error(batch)
        expected = float((weight * (agent.critic(batch["observation"]) - target) ** 2).mean())
    metrics = agent.learn(np.random.default_rng(0), 0.25)
    assert metrics["critic_loss"] == pytest.approx(expected, rel=1e-5)
    assert metrics["is_weight"] == pytest.approx(float(weight.mean()), rel=1e-6)
    np.testing.assert_allclose(agent.replay.tree.get(index),
                               (np.abs(d.numpy()) + 1e-3) ** 0.6, rtol=1e-6)


# ---------------------------------------------------------------- the actor memory


def test_positive_td_errors_enter_the_actor_memory_and_the_actor_moves():
    torch.manual_seed(0)
    agent = CACERDPER(DPERConfig(hidden=SMALL, batch_size=16, actor_lr=1e-3), 3, 1)
    agent.observe(**_transitions(32, reward=1000.0))  # d = r - V'(s) >> 0 (done)
    state = torch.from_numpy(agent.replay.data["observation"][:32])
    action = torch.from_numpy(agent.replay.data["action"][:32])

    def distance():
        with torch.no_grad():
            return float(((agent.actor(state) - action) ** 2).mean())

    before = distance()
    metrics = agent.learn(np.random.default_rng(0), 0.0)
    assert metrics["positive_fraction"] == 1.0 and metrics["actor_kept_fraction"] == 1.0
    assert distance() < before
    held = set(agent.actor_replay.slot_of)  # the critic memory's keys: each one once
    assert 0 < len(agent.actor_replay) == metrics["actor_buffer"] == len(held) <= 16
    assert held <= set(agent.replay.slot_of)
    for key in held:
        np.testing.assert_array_equal(
            agent.actor_replay.data["observation"][agent.actor_replay.slot_of[key]],
            agent.replay.data["observation"][agent.replay.slot_of[key]])
    for _ in range(5):  # found again: refreshed, not stored twice
        agent.learn(np.random.default_rng(1), 0.0)
    keys = agent.actor_replay.keys[agent.actor_replay.keys >= 0]
    assert len(agent.actor_replay) == len(keys) == len(set(keys.tolist())) <= 32


def test_negative_td_errors_do_not_enter_the_actor_memory():
    torch.manual_seed(0)
    agent = CACERDPER(DPERConfig(hidden=SMALL, batch_size=16), 3, 1)
    agent.observe(**_transitions(32, reward=-1000.0))
    before = [p.detach().clone() for p in agent.actor.parameters()]
    metrics = agent.learn(np.random.default_rng(0), 0.0)
    assert metrics["positive_fraction"] == 0.0 and len(agent.actor_replay) == 0
    assert "actor_kept_fraction" not in metrics and metrics["actor_loss"] == 0.0
    assert all(torch.equal(a, b) for a, b in zip(before, agent.actor.parameters()))


def test_a_retest_that_turns_d_non_positive_drops_the_transitions():
    torch.manual_seed(0)
    agent = CACERDPER(DPERConfig(hidden=SMALL, batch_size=16, tau=0.0), 3, 1)
    agent.observe(**_transitions(32, reward=1000.0))
    agent.learn(np.random.default_rng(0), 0.0)
    entered = len(agent.actor_replay)
    assert entered > 0
    with torch.no_grad():  # V'(s) = 1e6 everywhere from now on (tau 0: V' stays): d < 0
        agent.critic_target.net[-1].bias.fill_(1e6)
    before = [p.detach().clone() for p in agent.actor.parameters()]
    metrics = agent.learn(np.random.default_rng(5), 0.5)
    assert metrics["positive_fraction"] == 0.0 and metrics["actor_kept_fraction"] == 0.0
    assert 0 <= metrics["actor_buffer"] < entered
    assert all(torch.equal(a, b) for a, b in zip(before, agent.actor.parameters()))
    random = np.random.default_rng(6)
    for _ in range(30):  # every re-test fails: the actor memory empties, the actor stays put
        agent.learn(random, 1.0)
    assert len(agent.actor_replay) == 0
    assert all(torch.equal(a, b) for a, b in zip(before, agent.actor.parameters()))


def test_memory_sizes_default_from_buffer_size_and_configs_per_algo():
    agent = CACERDPER(FlockingConfig(hidden=SMALL, buffer_size=1000), 3, 1)
    assert isinstance(agent.config, DPERConfig)
    assert agent.replay.capacity == 1000 and agent.actor_replay.capacity == 500
    agent = CACERDPER(DPERConfig(hidden=SMALL, critic_buffer_size=300, actor_buffer_size=7), 3, 1)
    assert agent.replay.capacity == 300 and agent.actor_replay.capacity == 7
    plain = FlockingConfig()
    assert flocking_config("cacer", plain) is plain and flocking_config("ddpg", plain) is plain
    with pytest.raises(ValueError, match="FlockingConfig"):
        flocking_config("cacer", DPERConfig())
    with pytest.raises(ValueError, match="cacer-dper"):
        flocking_config("sac", plain)


# ---------------------------------------------------------------- training


def _tiny(algo_config=FlockingConfig, seed=0, episodes=8):
    return algo_config(seed=seed, episodes=episodes, num_envs=4, warmup=200, batch_size=16,
                       hidden=(32, 32), updates_per_step=1, log_every=4, checkpoint_every=4)


def test_train_cacer_dper_logs_writes_a_policy_and_is_deterministic(tmp_path):
    from rl.train import train_flocking

    a = train_flocking("cacer-dper", _tiny(), tmp_path / "a", progress=False, threads=1)
    b = train_flocking("cacer-dper", _tiny(DPERConfig), tmp_path / "b", progress=False,
                       tensorboard=False, threads=1)
    assert a["algo"] == "cacer-dper" and a["episodes"] == 8 and a["updates"] > 0
    assert any((tmp_path / "a" / "tensorboard").iterdir())
    assert a["final_gave"] == b["final_gave"]
    ma, mb = (ckpt.load(tmp_path / d / "checkpoint.pt").modules["actor"] for d in "ab")
    assert all(torch.equal(ma[k], mb[k]) for k in ma)
    with open(tmp_path / "a" / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2
    for column in ("positive_fraction", "actor_buffer", "is_weight", "actor_kept_fraction",
                   "beta", "critic_loss", "actor_loss"):
        assert rows[-1][column] != "", column
    assert 0 < float(rows[-1]["is_weight"]) <= 1 and float(rows[-1]["actor_buffer"]) >= 0
    config = json.loads((tmp_path / "a" / "config.json").read_text())
    assert config["algo"] == "cacer-dper" and config["config"]["alpha"] == 0.6
    policy = ckpt.load(tmp_path / "a" / "policy.pt", algo="cacer-dper")
    assert policy.kind == "policy" and set(policy.modules) == {"actor"}
    resumed = train_flocking("cacer-dper", _tiny(episodes=12), tmp_path / "a", progress=False,
                             resume=tmp_path / "a" / "checkpoint.pt", tensorboard=False, threads=1)
    assert resumed["episodes"] == 12  # the memories refill, as the FIFO one does
    with pytest.raises(ckpt.CheckpointError, match="not 'cacer'"):
        train_flocking("cacer", _tiny(), tmp_path / "x", resume=tmp_path / "a" / "checkpoint.pt",
                       progress=False, tensorboard=False, threads=1)


def test_cacer_still_trains_from_the_fifo_memory_and_is_deterministic(tmp_path, monkeypatch):
    from rl import replay, train

    samples = []

    class Spy(replay.ReplayBuffer):
        def sample(self, batch_size, random):
            samples.append(batch_size)
            return super().sample(batch_size, random)

    def refuse(*args, **kwargs):
        raise AssertionError("cacer built a prioritised memory")

    monkeypatch.setattr(train, "ReplayBuffer", Spy)
    monkeypatch.setattr(replay.PrioritizedReplayBuffer, "__init__", refuse)
    a = train.train_flocking("cacer", _tiny(), tmp_path / "a", progress=False,
                             tensorboard=False, threads=1)
    assert a["updates"] > 0 and samples == [16] * a["updates"]
    monkeypatch.undo()
    b = train.train_flocking("cacer", _tiny(), tmp_path / "b", progress=False,
                             tensorboard=False, threads=1)
    assert a["final_gave"] == b["final_gave"]
    assert "dper" not in (tmp_path / "a" / "config.json").read_text()
    config = json.loads((tmp_path / "a" / "config.json").read_text())["config"]
    assert set(config) == {f for f in FlockingConfig.__dataclass_fields__}


def test_cli_trains_cacer_dper_and_its_policy_flies_as_a_follower(tmp_path, capsys):
    from hut_mj.cli import main
    from hut_mj.policies import resolve
    from hut_mj.suite import flocking
    from rl.flocking import LearnedFollower

    run = tmp_path / "run"
    assert main(["train", "flocking", "--algo", "cacer-dper", "--episodes", "8", "--num-envs", "4",
                 "--run-dir", str(run), "--no-progress", "--threads", "1"]) == 0
    assert "cacer-dper: 8 episodes, 960 decisions" in capsys.readouterr().out
    follower = resolve(str(run / "policy.pt"))
    assert isinstance(follower, LearnedFollower) and follower.name == "cacer-dper"
    env = flocking.Flocking(followers=1)
    spec = env.action_spec()
    state = np.array([150.0, 40.0, 0.5, 0.0, 25.0, 0.1, 36.0, 95.0, 0.1])
    action = follower({"state": state})
    assert action.shape == spec.shape and np.all(action >= spec.minimum)
    assert np.all(action <= spec.maximum)
    assert main(["train", "flocking", "--algo", "cacer-dper", "--reproduce",
                 "--run-dir", str(tmp_path / "x")]) == 2
    assert "no cacer-dper checkpoint is shipped" in capsys.readouterr().err
