"""DDPG (Lillicrap et al. 2016), the paper's comparison for CACER: the same actor, the same
hidden layers and the same hyperparameters (``rl.flocking.FlockingConfig``); the critic
estimates Q(s, a) instead of V(s).

Per mini-batch of transitions (s, a, r, s', done) drawn from the FIFO replay memory:

1. the critic moves Q(s, a) towards ``r + gamma Q'(s', Act'(s')) (1 - done)`` (primes: target
   networks tracking with rate tau);
2. the actor ascends Q(s, Act(s)) (the deterministic policy gradient);
3. both targets move by Polyak averaging.

Acting: ``a ~ N(Act(s), sigma)`` clipped to [-1, 1], as CACER.
"""

from __future__ import annotations

import torch
from torch import nn

from rl.flocking import ActorCriticAgent, FlockingConfig, transitions
from rl.networks import QCritic, soft_update, target_copy


class DDPG(ActorCriticAgent):
    """The DDPG agent: the shared networks and optimisers (``ActorCriticAgent``) with a
    Q(s, a) critic and a target copy of the actor too, and DDPG's update.

    Args:
        config: shared flocking hyperparameters.
        observation_size, action_size: network input and output sizes.
    """

    algo = "ddpg"

    def __init__(self, config: FlockingConfig, observation_size: int, action_size: int):
        super().__init__(config, observation_size, action_size)
        self.actor_target = target_copy(self.actor)

    def make_critic(self, observation_size: int, action_size: int) -> nn.Module:
        return QCritic(observation_size, action_size, self.config.hidden)

    def update(self, batch: dict[str, torch.Tensor]) -> dict[str, float]:
        """One DDPG update on a mini-batch; returns the losses."""
        s, a, r, s2, done = transitions(batch)
        with torch.no_grad():
            target = r + self.config.gamma * (1.0 - done) * self.critic_target(
                s2, self.actor_target(s2))
        q = self.critic(s, a)
        critic_loss = nn.functional.mse_loss(q, target)
        self.critic_optimizer.zero_grad()
        critic_loss.backward()
        self.critic_optimizer.step()

        actor_loss = -self.critic(s, self.actor(s)).mean()
        self.actor_optimizer.zero_grad()
        actor_loss.backward()
        self.actor_optimizer.step()
        soft_update(self.critic_target, self.critic, self.config.tau)
        soft_update(self.actor_target, self.actor, self.config.tau)
        return dict(critic_loss=critic_loss.item(), actor_loss=actor_loss.item(),
                    value=q.mean().item())

    def modules(self) -> dict[str, nn.Module]:
        return dict(actor=self.actor, critic=self.critic, actor_target=self.actor_target,
                    critic_target=self.critic_target)
