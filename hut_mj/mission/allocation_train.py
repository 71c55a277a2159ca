"""Train the weapon allocation with skrl's MAPPO on ``AllocationVectorEnv``.

    python scripts/train_allocation.py --seeds 0-2            # three runs, learning curves
    python scripts/train_allocation.py --seeds 0-2 --ship best   # ship the best run's policy

Why skrl: of the libraries that train MAPPO/IPPO on PettingZoo-style environments, it installs
beside the project's CPU torch 2.13.0 without pulling another torch (BenchMARL pins a TorchRL
that pulls torch 2.14 and CUDA wheels; TorchRL alone installs cleanly but leaves the training
loop to the user), and it brings the whole loop: rollout memory, GAE, the clipped PPO update with
a centralised critic (MAPPO: each agent's value network reads the state, all three agents'
observations), the trainer. Nothing of the algorithm is written here: this module builds the
environment, the networks and skrl's configuration, runs skrl's ``SequentialTrainer``, and keeps
what the environment says of every mission (the learning curves) and the policies.

Training scenarios are ``TRAINING_SEED + 10_000 x seed`` on (random emergent events on), apart
from every scenario an experiment is quoted on (the allocation comparison's held-out seeds
start at ``allocation_experiment.ALLOCATION_SEED``). The last networks of a run are its policy
(no checkpoint is picked on evaluation scenarios).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hut_mj.mission.allocation import ARMED, CHOICES, FEATURES
from hut_mj.outputs import write_json

#: First training scenario of run seed 0 (run seed s: ``TRAINING_SEED + 10_000 s``).
TRAINING_SEED = 200_000


@dataclass
class AllocationTrainConfig:
    """Every setting of an allocation training run ([design]: ``steps`` sized so that three seeds
    train side by side in about an hour on a 2-core machine, 80 steps of 4 missions, about 20
    updates and 180 missions a run; skrl's MAPPO defaults otherwise).

    Attributes:
        seed: The run's seed (skrl's, torch's, numpy's; and its training scenarios).
        steps: Environment steps: one allocation decision in every copy each.
        num_envs: Missions flown side by side.
        rollouts: Steps between updates (skrl ``rollouts``): ``rollouts x num_envs`` decisions
            per update.
        learning_epochs, mini_batches: skrl's PPO epochs per update and minibatches per epoch.
        learning_rate: Adam's step size.
        discount, gae_lambda: Per decision (a mission has about two).
        ratio_clip, value_clip: PPO's clips.
        entropy_loss_scale: Entropy bonus.
        hidden: Policy network layers (``allocation_policy.network``).
        value_hidden: Centralised value network layers.
        random_events: Train under the scenarios' random emergent events.
        router, follower: How the missions fly (the runtime's defaults).
    """

    seed: int = 0
    steps: int = 80
    num_envs: int = 4
    rollouts: int = 4
    learning_epochs: int = 8
    mini_batches: int = 2
    learning_rate: float = 1e-3
    discount: float = 0.99
    gae_lambda: float = 0.95
    ratio_clip: float = 0.2
    value_clip: float = 0.2
    entropy_loss_scale: float = 0.01
    hidden: tuple[int, ...] = (64, 64)
    value_hidden: tuple[int, ...] = (128, 128)
    random_events: bool = True
    router: str = "astar"
    follower: str = "cacer"

    def __post_init__(self) -> None:
        for name in ("steps", "num_envs", "rollouts", "learning_epochs", "mini_batches"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if self.num_envs < 2:
            raise ValueError("num_envs must be >= 2 (skrl's sequential trainer steps vectorised environments)")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        self.hidden = tuple(int(h) for h in self.hidden)
        self.value_hidden = tuple(int(h) for h in self.value_hidden)

    @property
    def first_scenario(self) -> int:
        return TRAINING_SEED + 10_000 * self.seed


def _models(env, config: AllocationTrainConfig):
    """skrl models: per agent a categorical policy on its observation and a value network on the
    state (all agents' observations)."""
    import torch
    from skrl.models.torch import CategoricalMixin, DeterministicMixin, Model
    from torch import nn

    from hut_mj.mission.allocation_policy import network

    class Policy(CategoricalMixin, Model):
        def __init__(self, observation_space, state_space, action_space):
            Model.__init__(self, observation_space=observation_space, state_space=state_space,
                           action_space=action_space, device="cpu")
            CategoricalMixin.__init__(self, unnormalized_log_prob=True)
            self.net = network(config.hidden)

        def compute(self, inputs, role=""):
            return self.net(inputs["observations"]), {}

    class Value(DeterministicMixin, Model):
        def __init__(self, observation_space, state_space, action_space):
            Model.__init__(self, observation_space=observation_space, state_space=state_space,
                           action_space=action_space, device="cpu")
            DeterministicMixin.__init__(self, clip_actions=False)
            layers, width = [], len(ARMED) * FEATURES
            for size in config.value_hidden:
                layers += [nn.Linear(width, size), nn.Tanh()]
                width = size
            self.net = nn.Sequential(*layers, nn.Linear(width, 1))

        def compute(self, inputs, role=""):
            return self.net(inputs["states"]), {}

    torch.manual_seed(config.seed)  # the networks' initial weights (skrl.set_seed seeded the rest)
    models = {}
    for agent in ARMED:
        models[agent] = {"policy": Policy(env.observation_space(agent), env.state_space(agent), env.action_space(agent)),
                         "value": Value(env.observation_space(agent), env.state_space(agent), env.action_space(agent))}
    return models


def _wrapper():
    """skrl's PettingZoo wrapper, resetting without a seed: the environment keeps its own
    scenario seeds (skrl would reset it with its own key)."""
    from skrl.envs.wrappers.torch.pettingzoo_envs import PettingZooWrapper
    from skrl.utils.spaces.torch import flatten_tensorized_space, tensorize_space

    class Wrapper(PettingZooWrapper):
        def reset(self):
            observations, infos = self._env.reset()
            return ({uid: flatten_tensorized_space(tensorize_space(self.observation_spaces[uid], value,
                                                                   device=self.device))
                     for uid, value in observations.items()}, infos)

    return Wrapper


def train(config: AllocationTrainConfig, run_dir: str | Path, progress: bool = True) -> dict[str, Any]:
    """Train one run; write ``policy.pt``, ``curve.json`` and ``config.json`` into ``run_dir``.

    Returns:
        The run's summary (also in ``curve.json``): per mission its scenario, return, the
        reward's terms, success, missiles, losses, the allocations made; the wall time.
    """
    import skrl
    import torch
    from skrl.memories.torch import RandomMemory
    from skrl.multi_agents.torch.mappo import MAPPO, MAPPO_CFG
    from skrl.resources.preprocessors.torch import RunningStandardScaler
    from skrl.trainers.torch import SequentialTrainer

    from hut_mj.mission.allocation_env import AllocationVectorEnv
    from hut_mj.mission.allocation_policy import save_policy
    from hut_mj.mission.executor import MissionConfig

    run = Path(run_dir)
    run.mkdir(parents=True, exist_ok=True)
    skrl.config.torch.device = "cpu"
    skrl.utils.set_seed(config.seed, deterministic=True)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # small networks, small batches: more threads only spin
    started = time.perf_counter()
    try:
        env = AllocationVectorEnv(config.num_envs, config.first_scenario, config.random_events,
                                  MissionConfig(router=config.router, follower=config.follower))
        wrapped = _wrapper()(env)
        models = _models(wrapped, config)
        memories = {agent: RandomMemory(memory_size=config.rollouts, num_envs=config.num_envs, device="cpu")
                    for agent in ARMED}
        cfg = MAPPO_CFG(
            rollouts=config.rollouts, learning_epochs=config.learning_epochs, mini_batches=config.mini_batches,
            discount_factor=config.discount, gae_lambda=config.gae_lambda, learning_rate=config.learning_rate,
            ratio_clip=config.ratio_clip, value_clip=config.value_clip,
            entropy_loss_scale=config.entropy_loss_scale, value_preprocessor=RunningStandardScaler,
            # per agent: skrl 2.1 refuses a keyword dict that is not keyed by the agents (an empty one too)
            value_preprocessor_kwargs={a: {"size": 1, "device": "cpu"} for a in ARMED},
            observation_preprocessor_kwargs={a: {} for a in ARMED}, state_preprocessor_kwargs={a: {} for a in ARMED},
            learning_rate_scheduler_kwargs={a: {} for a in ARMED})
        cfg.experiment.directory = str(run)
        cfg.experiment.experiment_name = "skrl"
        cfg.experiment.write_interval = 0
        cfg.experiment.checkpoint_interval = 0
        agent = MAPPO(possible_agents=list(ARMED), models=models, memories=memories,
                      observation_spaces=wrapped.observation_spaces, state_spaces=wrapped.state_spaces,
                      action_spaces=wrapped.action_spaces, device="cpu", cfg=cfg)
        trainer = SequentialTrainer(env=wrapped, agents=agent,
                                    cfg={"timesteps": config.steps, "headless": True,
                                         "disable_progressbar": not progress,
                                         # skrl would keep the missions until the interpreter exits
                                         # (and log to a stream that may be gone by then)
                                         "close_environment_at_exit": False})
        trainer.train()
        networks = {name: models[name]["policy"].net for name in ARMED}
        wall = time.perf_counter() - started
        reference = _reference(networks, env)
        summary = {"config": config_dict(config), "wall_seconds": wall, "missions": env.finished,
                   "reference": reference}
        save_policy(run / "policy.pt", networks, config_dict(config),
                    {"steps": config.steps, "missions": len(env.finished), "wall_seconds": wall,
                     "reference": reference})
        write_json(run / "curve.json", summary)
        write_json(run / "config.json", config_dict(config))
        return summary
    finally:
        torch.set_num_threads(threads)


def _reference(networks, env) -> dict[str, Any]:
    """The trained networks' answers on the last decisions the run saw: the shipped policy's
    guard (``tests/test_marl.py``) checks a loaded checkpoint answers them alike."""
    import torch

    observed = env._observe()
    out = {}
    with torch.no_grad():
        for name in ARMED:
            x = torch.as_tensor(observed[name])
            p = torch.softmax(networks[name](x), dim=-1)[:, 1]
            out[name] = {"observations": observed[name].tolist(), "p_suppress": p.tolist()}
    return out


def config_dict(config: AllocationTrainConfig) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(config).items()}


def config_from_dict(data: dict[str, Any]) -> AllocationTrainConfig:
    names = {f.name for f in dataclasses.fields(AllocationTrainConfig)}
    unknown = set(data) - names
    if unknown:
        raise ValueError(f"unknown allocation training settings {sorted(unknown)}; known: {sorted(names)}")
    return AllocationTrainConfig(**data)


def train_unit(config: dict[str, Any], run_dir: str, progress: bool = False) -> dict[str, Any]:
    """One run as a unit of a sweep (``hut_mj.scaleout``); ``progress`` shows skrl's bar of its
    steps (for runs in this process, not Ray tasks)."""
    return train(config_from_dict(config), run_dir, progress=progress)


def curve(missions: list[dict[str, Any]], window: int = 40) -> dict[str, list[float]]:
    """A run's learning curve: the running means over ``window`` missions of the return, the
    success rate, and the share of decisions that suppressed, at every mission."""
    returns = np.array([m["return"] for m in missions], float)
    success = np.array([m["success"] for m in missions], float)
    suppress = [np.mean([a["choice"][0] == "suppress" for a in m["allocations"]]) if m["allocations"] else np.nan
                for m in missions]

    def running(x: np.ndarray) -> list[float]:
        out = []
        for i in range(len(x)):
            part = x[max(0, i + 1 - window):i + 1]
            part = part[np.isfinite(part)]
            out.append(float(part.mean()) if len(part) else float("nan"))
        return out

    return {"missions": list(range(1, len(missions) + 1)), "return": running(returns),
            "success": running(success), "suppress": running(np.array(suppress, float))}


__all__ = ["AllocationTrainConfig", "train", "train_unit", "curve", "config_dict", "config_from_dict",
           "TRAINING_SEED", "CHOICES"]
