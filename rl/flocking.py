"""What CACER and DDPG share on the flocking suite: the hyperparameters (the paper compares
them "with the same networks and parameters"), the construction of their networks and
optimisers and their acting (``ActorCriticAgent``), the observation features, the action
scaling, and the learned follower that plugs into ``control.followers``.

Each follower's 9-dimensional observation block is one sample: one policy is shared by every
follower (the paper's followers fly fixed different altitudes so they can share it), so a policy
trained with one follower flies any number of them.
"""

from __future__ import annotations

import abc

from dataclasses import dataclass, fields

import numpy as np
import torch
from torch import nn

from hut_mj.suite import flocking
from rl.networks import Actor, target_copy

STATE_SIZE = 9
ACTION_SIZE = 2

# fixed feature scaling (so a checkpoint's input means the same on every run): metres by 100,
# speeds as the offset from 30 m/s over 10 m/s, angles in radians over 0.5 (roll) or 1 (heading)
_OFFSET = np.array([0, 0, 0, 0, 30.0, 0, 30.0, 0, 0])
_SCALE = np.array([100.0, 100.0, 1.0, 0.5, 10.0, 0.5, 10.0, 100.0, 0.5])


@dataclass
class FlockingConfig:
    """Hyperparameters of CACER and DDPG on the flocking suite (shared by both).

    Attributes:
        task: flocking task trained on (``heading90``: initial heading differences in [-90,
            90] deg, which holds the other two conditions; from ``follow``'s reversed starts
            the follower falls ~1 km behind and cannot catch up within an episode).
        seed: seeds the networks, the exploration and the training episodes.
        episodes: training episodes (each 120 decisions).
        num_envs: batched copies stepped together.
        gamma: discount per 0.5 s decision (an effective horizon of ~16 s: a 90 deg rejoin).
        reward_scale: the critic learns from ``reward_scale * r`` (a follower lost 1 km away
            earns about -16 per decision; scaling keeps values near 1 and does not change the
            optimal policy).
        actor_lr, critic_lr: Adam learning rates.
        batch_size: mini-batch drawn from the replay memory per update.
        buffer_size: FIFO replay capacity in transitions (at 120 decisions an episode, 50k
            holds the last ~420 episodes). CACER's V(s) is the value of the policies in the
            memory, so a short memory keeps its TD-error test close to the current policy.
        warmup: transitions of uniformly random actions before learning starts.
        updates_per_step: gradient updates per batched step (num_envs decisions).
        exploration_sigma: std of the Gaussian exploration noise on the normalised action
            (0.3: +-9 deg of roll, +-3 m/s; CACER only learns from the actions it tries).
        tau: Polyak rate of the target networks (critic bootstrap; DDPG's actor target).
        hidden: hidden widths of actor and critic (paper: 512-512-256).
        checkpoint_every: episodes between checkpoints.
        log_every: episodes between log rows.
    """

    task: str = "heading90"
    seed: int = 0
    episodes: int = 1600
    num_envs: int = 64
    gamma: float = 0.97
    reward_scale: float = 0.1
    actor_lr: float = 5e-4
    critic_lr: float = 5e-4
    batch_size: int = 128
    buffer_size: int = 50_000
    warmup: int = 6_400
    updates_per_step: int = 8
    exploration_sigma: float = 0.3
    tau: float = 0.005
    hidden: tuple[int, ...] = (512, 512, 256)
    checkpoint_every: int = 400
    log_every: int = 100


@dataclass
class DPERConfig(FlockingConfig):
    """Hyperparameters of CACER-DPER (``rl.cacer.CACERDPER``): ``FlockingConfig``'s, and those
    of its double prioritised experience replay. The authors do not publish these, so each is
    our choice [design] (defaults of prioritised replay, Schaul et al. 2016). ``buffer_size``
    only sizes the memories when their own sizes are None; ``batch_size`` is the size of each
    of the two mini-batches (critic's and actor's).

    Attributes:
        alpha: [design] priority exponent: the critic memory samples in proportion to
            ``(|d| + priority_eps) ** alpha``, the actor memory to ``d ** alpha``.
        beta0: [design] importance-sampling exponent at the start of training, annealed
            linearly to 1 at ``episodes``.
        priority_eps: [design] added to ``|d|`` so that no transition in the critic memory
            has priority 0.
        critic_buffer_size: [design] transitions the critic memory keeps (all of them, the
            oldest overwritten first); None: ``buffer_size``.
        actor_buffer_size: [design] transitions with d > 0 the actor memory keeps; None:
            ``buffer_size // 2``.
    """

    alpha: float = 0.6
    beta0: float = 0.4
    priority_eps: float = 1e-3
    critic_buffer_size: int | None = None
    actor_buffer_size: int | None = None


FLOCKING_CONFIGS = {"cacer": FlockingConfig, "ddpg": FlockingConfig, "cacer-dper": DPERConfig}


def flocking_config(algo: str, config: FlockingConfig) -> FlockingConfig:
    """``config`` as the configuration ``algo`` trains with: cacer and ddpg take a
    ``FlockingConfig`` as it is; cacer-dper a ``DPERConfig``, made from a plain
    ``FlockingConfig`` with the replay's defaults."""
    if algo not in FLOCKING_CONFIGS:
        raise ValueError(f"flocking trains {', '.join(map(repr, FLOCKING_CONFIGS))}, not {algo!r}")
    cls = FLOCKING_CONFIGS[algo]
    if isinstance(config, cls) and (cls is DPERConfig or not isinstance(config, DPERConfig)):
        return config
    if cls is DPERConfig and isinstance(config, FlockingConfig):
        return DPERConfig(**{f.name: getattr(config, f.name) for f in fields(FlockingConfig)})
    raise ValueError(f"{algo} trains with a {cls.__name__}, not a {type(config).__name__}")


def transition_fields(observation_size: int, action_size: int) -> dict:
    """The fields of one flocking transition (s, a, r, s', done), as the replay memories
    take them."""
    return dict(observation=((observation_size,), np.float32),
                action=((action_size,), np.float32), reward=((), np.float32),
                next_observation=((observation_size,), np.float32), done=((), np.float32))


class ActorCriticAgent(abc.ABC):
    """What CACER and DDPG share, built from one ``FlockingConfig`` (the paper's "same networks
    and parameters"): the actor, a critic, the critic's frozen target copy, the two Adam
    optimisers, the networks a checkpoint holds, and acting ``a ~ N(Act(s), sigma)`` clipped to
    [-1, 1]. A subclass names its ``algo``, builds its critic (``make_critic``) and updates.

    Args:
        config: shared flocking hyperparameters.
        observation_size, action_size: network input and output sizes.
    """

    algo: str

    def __init__(self, config: FlockingConfig, observation_size: int, action_size: int):
        self.config = config
        self.actor = Actor(observation_size, action_size, config.hidden)
        self.critic = self.make_critic(observation_size, action_size)
        self.critic_target = target_copy(self.critic)
        self.actor_optimizer = torch.optim.Adam(self.actor.parameters(), lr=config.actor_lr)
        self.critic_optimizer = torch.optim.Adam(self.critic.parameters(), lr=config.critic_lr)

    @abc.abstractmethod
    def make_critic(self, observation_size: int, action_size: int) -> nn.Module:
        """The critic network (CACER's V(s), DDPG's Q(s, a)) with ``config.hidden`` layers."""

    def act(self, observation: np.ndarray, random: np.random.Generator | None = None
            ) -> np.ndarray:
        """Normalised actions for (B, obs) features; Gaussian exploration when ``random``."""
        with torch.no_grad():
            mean = self.actor(torch.from_numpy(observation)).numpy()
        if random is None:
            return mean
        noise = random.normal(0.0, self.config.exploration_sigma, mean.shape)
        return np.clip(mean + noise, -1.0, 1.0).astype(np.float32)

    def modules(self) -> dict[str, nn.Module]:
        """The networks a training checkpoint holds, by name."""
        return dict(actor=self.actor, critic=self.critic, critic_target=self.critic_target)

    def optimizers(self) -> dict[str, torch.optim.Optimizer]:
        return dict(actor=self.actor_optimizer, critic=self.critic_optimizer)


def transitions(batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, ...]:
    """(s, a, r, s', done) of a replay mini-batch."""
    return tuple(batch[k] for k in ("observation", "action", "reward", "next_observation",
                                    "done"))


def features(state: np.ndarray) -> np.ndarray:
    """Scaled network input from flocking observation blocks (..., 9)."""
    return ((np.asarray(state, float) - _OFFSET) / _SCALE).astype(np.float32)


class ActionScale:
    """Normalised actions in [-1, 1]^2 <-> (roll rad, speed m/s) inside the task's bounds."""

    def __init__(self):
        low, high = flocking.Flocking().speed_band
        self.low = np.array([-flocking.MAX_ROLL, low])
        self.high = np.array([flocking.MAX_ROLL, high])

    def to_env(self, normalised: np.ndarray) -> np.ndarray:
        u = np.clip(normalised, -1.0, 1.0)
        return self.low + (u + 1.0) * 0.5 * (self.high - self.low)

    def to_normalised(self, action: np.ndarray) -> np.ndarray:
        return 2.0 * (np.asarray(action) - self.low) / (self.high - self.low) - 1.0


class LearnedFollower:
    """A trained actor as a ``control.followers`` follower (deterministic: no exploration).

    Args:
        actor: the policy network (normalised actions).
        name: shown in tables.
    """

    def __init__(self, actor: torch.nn.Module, name: str = "learned"):
        self.actor = actor.eval()
        self.name = name
        self.scale = ActionScale()

    def reset(self) -> None:
        pass

    def __call__(self, observation) -> np.ndarray:
        state = np.asarray(observation["state"], float)
        batched = state.ndim == 2
        blocks = (state if batched else state[None]).reshape(-1, STATE_SIZE)
        if not np.all(np.isfinite(blocks)):
            raise ValueError("flocking observation contains NaN or inf; the follower cannot act")
        with torch.no_grad():
            u = self.actor(torch.from_numpy(features(blocks))).numpy().astype(float)
        action = self.scale.to_env(u).reshape(state.shape[0] if batched else 1, -1)
        return action if batched else action[0]

