"""Trained policies by name: the shipped CACER, DDPG and D3QN checkpoints
(``rl/checkpoints/*.pt``), or any run's ``policy.pt`` / ``checkpoint.pt`` by path (a CACER-DPER
run's too: none is shipped).

    follower("cacer")          a control.followers follower flying the flocking suite
    planner("d3qn")            a pathplan policy (observation -> roll index)

``rl.providers`` registers ``cacer``, ``ddpg``, ``d3qn`` (and ``*.pt`` paths) in
``control.registry`` through this module, so the comparison harness, ``hut view`` and the
mission fly them like any follower or planner (``hut_mj.policies``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from rl import checkpoint as ckpt
from rl import runs

CHECKPOINTS = Path(__file__).parent / "checkpoints"
SHIPPED = {"cacer": "cacer.pt", "ddpg": "ddpg.pt", "d3qn": "d3qn.pt"}
FLOCKING_ALGOS = ("cacer", "ddpg", "cacer-dper")


def checkpoint_path(name_or_path: str | Path) -> Path:
    """The file of a shipped policy name, or the path itself.

    Raises:
        FileNotFoundError: a shipped name whose file is missing (names the retrain command).
    """
    if str(name_or_path) in SHIPPED:
        path = CHECKPOINTS / SHIPPED[str(name_or_path)]
        if not path.is_file():
            domain = "pathplan" if name_or_path == "d3qn" else "flocking"
            raise FileNotFoundError(f"the shipped {name_or_path} checkpoint {path} is missing; "
                                    f"retrain it with `hut train {domain} --algo {name_or_path} "
                                    "--reproduce`")
        return path
    return Path(name_or_path)


def shipped_config(algo: str) -> dict:
    """The configuration the shipped ``algo`` checkpoint was trained with."""
    if algo not in SHIPPED:
        raise FileNotFoundError(f"no {algo} checkpoint is shipped (only {', '.join(SHIPPED)}), "
                                "so there is no configuration to reproduce; train without "
                                "--reproduce")
    return ckpt.load(checkpoint_path(algo), algo=algo).config


def load_flocking_actor(name_or_path="cacer") -> tuple[torch.nn.Module, ckpt.Checkpoint]:
    """The actor network of a CACER, DDPG or CACER-DPER checkpoint (on the CPU, eval mode)."""
    from rl.flocking import ACTION_SIZE, FLOCKING_CONFIGS, STATE_SIZE
    from rl.networks import Actor

    path = checkpoint_path(name_or_path)
    checkpoint = ckpt.load(path, spaces=dict(observation=[STATE_SIZE], action=[ACTION_SIZE]))
    if checkpoint.algo not in FLOCKING_ALGOS:
        raise ckpt.CheckpointError(f"{path} is a {checkpoint.algo!r} checkpoint; a flocking "
                                   f"follower needs one of {FLOCKING_ALGOS}")
    config = runs.config_from_dict(FLOCKING_CONFIGS[checkpoint.algo], checkpoint.config)
    actor = Actor(STATE_SIZE, ACTION_SIZE, config.hidden)
    ckpt.load_module(actor, checkpoint.modules.get("actor", {}), "actor", path)
    return actor.eval(), checkpoint


def follower(name_or_path="cacer"):
    """A deterministic flocking follower from a CACER/DDPG/CACER-DPER checkpoint."""
    from rl.flocking import LearnedFollower

    actor, checkpoint = load_flocking_actor(name_or_path)
    return LearnedFollower(actor, name=checkpoint.algo)


class D3QNPlanner:
    """A trained D3QN as a pathplan policy: greedy roll index from the observation (one, or
    batched with a leading axis)."""

    def __init__(self, network: torch.nn.Module):
        self.network = network.eval()

    def reset(self) -> None:
        pass

    def __call__(self, observation):
        from rl.d3qn import features

        state = np.asarray(observation["state"], float)
        maps = np.asarray(observation["situation"])
        batched = state.ndim == 2
        if not batched:
            state, maps = state[None], maps[None]
        if state.shape[1] != 8:
            raise ValueError(f"pathplan state has {state.shape[1]} entries, D3QN needs 8")
        if not np.all(np.isfinite(state)):
            raise ValueError("pathplan observation contains NaN or inf; the planner cannot act")
        with torch.no_grad():
            q = self.network(torch.from_numpy(np.ascontiguousarray(maps)),
                             torch.from_numpy(features(state, maps)))
        action = q.argmax(dim=-1).numpy()
        return action if batched else int(action[0])


def planner(name_or_path="d3qn") -> D3QNPlanner:
    """A greedy pathplan policy from a D3QN checkpoint."""
    from hut_mj.suite import pathplan
    from rl.d3qn import FEATURE_SIZE, D3QNConfig
    from rl.networks import DuelingQNetwork

    path = checkpoint_path(name_or_path)
    checkpoint = ckpt.load(path, algo="d3qn")
    config = runs.config_from_dict(D3QNConfig, checkpoint.config)
    expected = [pathplan.MAP_SIZE, pathplan.MAP_SIZE, 3 * pathplan.FRAMES, FEATURE_SIZE]
    if list(checkpoint.spaces.get("observation", [])) != expected:
        raise ckpt.CheckpointError(f"{path} was trained for observation {checkpoint.spaces.get('observation')}, "
                                   f"this pathplan task has {expected}; retrain it")
    network = DuelingQNetwork(3 * pathplan.FRAMES, FEATURE_SIZE, len(pathplan.ROLLS),
                              config.stream_width)
    ckpt.load_module(network, checkpoint.modules.get("q", {}), "q", path)
    return D3QNPlanner(network)
