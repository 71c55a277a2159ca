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
that is CACLA's only learning signal. Measured on seed 0 (episodes 256 / 512 / 704), d from
``V'(s') - V(s)`` gave GAve -4.22 / -2.16 / -1.46; from ``V'(s') - V'(s)`` -2.00 / -1.07 /
-0.81. Two other variants did nothing measurable: CACLA+Var (a transition counts
``ceil(d / std d)`` times) left the first 256 episodes bit-identical, as no positive d
exceeded one std, and starting V at the first batch's ``mean r / (1 - gamma)`` (the random
warm-up's value) made d positive for random actions (GAve -10.5 at 256 episodes). Nor does the
target's rate help: at tau 0.002 / 0.005 / 0.02 / 0.05 / 1 (no target) seed 0 reached GAve -1.61 /
-1.07 / -1.57 / -2.00 / -2.48 at 512 episodes; a faster V' lets half the transitions pass the
test, mostly exploration noise the critic cannot yet tell apart. For the same reason centring d
on its batch mean (GAve -8.28 at 512) and 5-step returns (-4.39) learned far more slowly, while
passing only the top 10 % or 25 % of d stayed within 0.05 of this rule. A second FIFO memory
of the d > 0 transitions for the actor (Wang et al. 2019's double replay, without priorities)
gained at 256 episodes on seed 0 and lost on seed 1; over seeds 0-2 it matched this rule from
512 episodes on (docs/rl.md).

Acting: ``a ~ N(Act(s), sigma)`` clipped to [-1, 1], the normalised action range.
"""

from __future__ import annotations

import copy

import torch
from torch import nn

from rl.flocking import FlockingConfig, GaussianActing, transitions
from rl.networks import Actor, ValueCritic, soft_update


class CACER(GaussianActing):
    """The CACER agent (networks, optimisers, act and update).

    Args:
        config: shared flocking hyperparameters.
        observation_size, action_size: network input and output sizes.
    """

    algo = "cacer"

    def __init__(self, config: FlockingConfig, observation_size: int, action_size: int):
        self.config = config
        self.actor = Actor(observation_size, action_size, config.hidden)
        self.critic = ValueCritic(observation_size, config.hidden)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_optimizer = torch.optim.Adam(self.actor.parameters(), lr=config.actor_lr)
        self.critic_optimizer = torch.optim.Adam(self.critic.parameters(), lr=config.critic_lr)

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

    def modules(self) -> dict[str, nn.Module]:
        return dict(actor=self.actor, critic=self.critic, critic_target=self.critic_target)

    def optimizers(self) -> dict[str, torch.optim.Optimizer]:
        return dict(actor=self.actor_optimizer, critic=self.critic_optimizer)
