"""CACER: the continuous actor-critic learning automaton (CACLA) with experience replay
(paper sec. 5.1).

Per mini-batch of transitions (s, a, r, s', done) drawn from the FIFO replay memory:

1. the critic moves V(s) towards ``r + gamma V'(s') (1 - done)`` (mean squared error), V' the
   critic's slowly tracking target copy (our stabiliser; ``tau = 1`` recovers the plain
   critic);
2. TD error ``d = r + gamma V'(s') (1 - done) - V'(s)``, both terms from the same network;
3. the actor moves Act(s) towards the taken action ``a`` only for the transitions with
   ``d > 0`` (CACLA's rule: the action turned out better than expected), by mean squared
   error on those; with none positive the actor does not move.

Why one network in d: V' lags V by about 1/tau updates, and while the values are still
settling ``V'(s') - V(s)`` carries that lag, different in every state, into the sign test
that is CACLA's only learning signal; with both terms from V' the lag cancels. The lag is also
why the target helps: a faster V' lets more transitions pass the test early on, mostly
exploration noise the critic cannot yet tell apart.

Acting: ``a ~ N(Act(s), sigma)`` clipped to [-1, 1], the normalised action range.
"""

from __future__ import annotations

import torch
from torch import nn

from rl.flocking import ActorCriticAgent, transitions
from rl.networks import ValueCritic, soft_update


class CACER(ActorCriticAgent):
    """The CACER agent: the shared networks and optimisers (``ActorCriticAgent``) with a V(s)
    critic, and CACER's update.

    Args:
        config: shared flocking hyperparameters.
        observation_size, action_size: network input and output sizes.
    """

    algo = "cacer"

    def make_critic(self, observation_size: int, action_size: int) -> nn.Module:
        return ValueCritic(observation_size, self.config.hidden)

    def update(self, batch: dict[str, torch.Tensor]) -> dict[str, float]:
        """One CACER update on a mini-batch; returns losses and the share of d > 0."""
        s, a, r, s2, done = transitions(batch)
        with torch.no_grad():
            target = r + self.config.gamma * (1.0 - done) * self.critic_target(s2)
            td_error = target - self.critic_target(s)
        value = self.critic(s)
        critic_loss = nn.functional.mse_loss(value, target)
        self.critic_optimizer.zero_grad()
        critic_loss.backward()
        self.critic_optimizer.step()

        positive = td_error > 0
        actor_loss = torch.zeros(())
        if positive.any():
            actor_loss = ((self.actor(s[positive]) - a[positive]) ** 2).sum(-1).mean()
            self.actor_optimizer.zero_grad()
            actor_loss.backward()
            self.actor_optimizer.step()
        soft_update(self.critic_target, self.critic, self.config.tau)
        return dict(critic_loss=critic_loss.item(), actor_loss=actor_loss.item(),
                    positive_fraction=positive.float().mean().item(),
                    value=value.mean().item())
