"""Gymnasium views of the suites: one env per task, and a vector env over the batch.

    import gymnasium, hut_mj.suite.gym  # registers every task
    env = gymnasium.make("hut_mj/Flocking-follow-v0")
    venv = hut_mj.suite.gym.make_vector("flocking", "follow", num_envs=64)

Observations are the dm_control dicts as ``spaces.Dict`` of ``Box``es; actions a ``Box`` (or
``Discrete`` for pathplan). ``terminated`` is the task ending an episode (discount 0),
``truncated`` the time limit. ``reset(seed=...)`` reseeds the task's episode generator.
"""

from __future__ import annotations

import numpy as np
import gymnasium
from dm_env import specs
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from hut_mj import suite
from hut_mj.suite.batched import LAST, BatchedEnv


def env_id(domain: str, task: str) -> str:
    return f"hut_mj/{domain.capitalize()}-{task}-v0"


def _space(spec) -> spaces.Space:
    if isinstance(spec, specs.DiscreteArray):
        return spaces.Discrete(spec.num_values)
    if isinstance(spec, specs.BoundedArray):
        low = np.broadcast_to(spec.minimum, spec.shape).astype(spec.dtype)
        high = np.broadcast_to(spec.maximum, spec.shape).astype(spec.dtype)
        return spaces.Box(low, high, spec.shape, spec.dtype)
    return spaces.Box(-np.inf, np.inf, spec.shape, np.float64)


def _observation_space(obs_spec) -> spaces.Dict:
    return spaces.Dict({k: _space(v) for k, v in obs_spec.items()})


def _cast(observation, space: spaces.Dict) -> dict:
    return {k: np.asarray(v, dtype=space[k].dtype) for k, v in observation.items()}


class SuiteEnv(gymnasium.Env):
    """One suite task as a gymnasium environment."""

    metadata = {"render_modes": []}

    def __init__(self, domain: str, task: str, task_kwargs=None):
        self.domain, self.task = domain, task
        self._task_kwargs = dict(task_kwargs or {})
        self._env = suite.load(domain, task, task_kwargs=self._task_kwargs)
        self.observation_space = _observation_space(self._env.observation_spec())
        self.action_space = _space(self._env.action_spec())

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            self._env.task._random = np.random.RandomState(seed)
        step = self._env.reset()
        return _cast(step.observation, self.observation_space), {}

    def step(self, action):
        step = self._env.step(action)
        terminated = bool(step.last() and step.discount == 0.0)
        truncated = bool(step.last() and not terminated)
        return (_cast(step.observation, self.observation_space), float(step.reward),
                terminated, truncated, {})


class SuiteVectorEnv(VectorEnv):
    """``num_envs`` copies of a task over ``mujoco.batch.Batch`` (same-step autoreset: the
    terminal observation is in ``info["final_obs"]`` for the copies that ended)."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, domain: str, task: str, num_envs: int, seed: int = 0, task_kwargs=None,
                 nthread: int = 0):
        self._batch = BatchedEnv(domain, task, num_envs, seed=seed, task_kwargs=task_kwargs,
                                 nthread=nthread)
        self.num_envs = num_envs
        self.single_observation_space = _observation_space(self._batch.observation_spec())
        self.single_action_space = _space(self._batch.action_spec())
        self.observation_space = gymnasium.vector.utils.batch_space(
            self.single_observation_space, num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space,
                                                               num_envs)

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            seeds = seed if isinstance(seed, (list, tuple)) else [seed + i
                                                                   for i in range(self.num_envs)]
            self._batch.randoms = [np.random.RandomState(s) for s in seeds]
        step = self._batch.reset()
        return _cast(step.observation, self.single_observation_space), {}

    def step(self, actions):
        actions = np.asarray(actions)
        if isinstance(self.single_action_space, spaces.Discrete):
            actions = actions.reshape(self.num_envs)
        step = self._batch.step(actions)
        last = step.step_type == LAST
        terminated = last & (step.discount == 0.0)
        truncated = last & ~terminated
        info = {}
        if step.final_observation is not None:
            info["final_obs"] = _cast(step.final_observation, self.single_observation_space)
            info["_final_obs"] = last
        return (_cast(step.observation, self.single_observation_space), step.reward.copy(),
                terminated, truncated, info)


def make_vector(domain: str, task: str, num_envs: int, seed: int = 0, **kwargs) -> SuiteVectorEnv:
    return SuiteVectorEnv(domain, task, num_envs, seed=seed, **kwargs)


def register_all() -> list[str]:
    """Register every suite task with gymnasium (idempotent); return the ids."""
    ids = []
    for domain, task in suite.ALL_TASKS:
        name = env_id(domain, task)
        if name not in gymnasium.registry:
            gymnasium.register(id=name, entry_point="hut_mj.suite.gym:SuiteEnv",
                               kwargs=dict(domain=domain, task=task),
                               vector_entry_point="hut_mj.suite.gym:SuiteVectorEnv")
        ids.append(name)
    return ids


register_all()
