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

``CACERDPER`` (``--algo cacer-dper``) is a variant beside it: the same networks, d and actor
rule, with the authors' double prioritised experience replay in place of the FIFO memory.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from rl.flocking import (ActorCriticAgent, FlockingConfig, flocking_config, transition_fields,
                         transitions)
from rl.networks import ValueCritic, soft_update
from rl.replay import PrioritizedReplayBuffer, annealed_beta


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


class CACERDPER(ActorCriticAgent):
    """CACER with the authors' double prioritised experience replay (DPER; Wang, Yan, Xiang,
    Zhou, ACML 2019): a variant beside ``CACER``, with its networks, its critic target, its
    TD error d and its actor rule, but two prioritised memories in place of the FIFO one.

    Per ``learn`` call (``updates_per_step`` of them per batched step):

    1. critic: a mini-batch drawn from the critic memory (every transition, ``observe``d at
       the largest priority so far) in proportion to ``(|d| + eps) ** alpha``; the critic moves
       V(s) towards ``r + gamma V'(s') (1 - done)`` by mean squared error weighted with the
       importance-sampling weights ``w = (N P(i)) ** -beta / max w`` (beta annealed linearly
       from ``beta0`` to 1 over the training's episodes); the batch's priorities become
       ``(|d| + eps) ** alpha`` of its d (computed as CACER's, both terms from V', which does not
       change until the Polyak step at the end);
    2. the batch's transitions with d > 0 are copied into the actor memory at priority
       ``d ** alpha`` (one already there takes the new priority: each transition is there once);
    3. actor: a second mini-batch of ``batch_size`` drawn from the actor memory in proportion
       to priority; d is computed again under the current V', the transitions no longer
       positive are dropped from the actor memory and not used, the actor moves Act(s) towards
       the taken action on the rest (CACLA's rule, mean squared error, unweighted [design]),
       and their priorities become ``d ** alpha``;
    4. V' moves towards V by Polyak averaging (rate tau), as CACER's.

    The memories are not checkpointed (a resumed run refills them, as the FIFO memory).

    Args:
        config: ``DPERConfig`` (a plain ``FlockingConfig`` takes the replay's defaults).
        observation_size, action_size: network input and output sizes.
    """

    algo = "cacer-dper"

    def __init__(self, config: FlockingConfig, observation_size: int, action_size: int):
        config = flocking_config(self.algo, config)
        super().__init__(config, observation_size, action_size)
        memory = transition_fields(observation_size, action_size)
        self.replay = PrioritizedReplayBuffer(config.critic_buffer_size or config.buffer_size,
                                              memory)
        self.actor_replay = PrioritizedReplayBuffer(
            config.actor_buffer_size or max(1, config.buffer_size // 2), memory)

    def make_critic(self, observation_size: int, action_size: int) -> nn.Module:
        return ValueCritic(observation_size, self.config.hidden)

    def observe(self, **batch: np.ndarray) -> None:
        """Store transitions (s, a, r, s', done as ``transition_fields``) in the critic memory
        at the largest priority so far."""
        self.replay.add(**batch)

    def td_error(self, batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        """(target, d) of a mini-batch: CACER's ``r + gamma V'(s') (1 - done)`` and
        ``d = target - V'(s)``."""
        _, _, r, s2, done = transitions(batch)
        with torch.no_grad():
            target = r + self.config.gamma * (1.0 - done) * self.critic_target(s2)
            return target, target - self.critic_target(batch["observation"])

    def learn(self, random: np.random.Generator, progress: float) -> dict[str, float]:
        """One DPER update (the class's steps 1-4), its mini-batches drawn with ``random``;
        ``progress`` is the fraction of training done (it anneals beta). Returns the losses,
        the share of d > 0 in the critic batch (``positive_fraction``), the share of the actor
        batch still positive on the re-test (``actor_kept_fraction``), the actor memory's
        size after it (``actor_buffer``), the mean importance-sampling weight
        (``is_weight``) and beta."""
        config = self.config
        beta = annealed_beta(config.beta0, progress)
        index, batch = self.replay.sample(config.batch_size, random)
        weight = torch.from_numpy(self.replay.weights(index, beta))
        target, td_error = self.td_error(batch)
        value = self.critic(batch["observation"])
        critic_loss = (weight * (value - target) ** 2).mean()
        self.critic_optimizer.zero_grad()
        critic_loss.backward()
        self.critic_optimizer.step()
        d = td_error.numpy().astype(float)
        self.replay.update(index, (np.abs(d) + config.priority_eps) ** config.alpha)

        positive = d > 0
        if positive.any():
            found = index[positive]
            self.actor_replay.add(priority=d[positive] ** config.alpha,
                                  key=self.replay.keys[found],
                                  **{name: array[found] for name, array in self.replay.data.items()})
        metrics = dict(positive_fraction=float(positive.mean()))
        actor_loss = torch.zeros(())
        if len(self.actor_replay):
            actor_index, actor_batch = self.actor_replay.sample(config.batch_size, random)
            retest = self.td_error(actor_batch)[1].numpy().astype(float)
            kept = retest > 0
            self.actor_replay.remove(actor_index[~kept])
            self.actor_replay.update(actor_index[kept], retest[kept] ** config.alpha)
            metrics["actor_kept_fraction"] = float(kept.mean())
            if kept.any():
                s, a = actor_batch["observation"], actor_batch["action"]
                mask = torch.from_numpy(kept)
                actor_loss = ((self.actor(s[mask]) - a[mask]) ** 2).sum(-1).mean()
                self.actor_optimizer.zero_grad()
                actor_loss.backward()
                self.actor_optimizer.step()
        soft_update(self.critic_target, self.critic, config.tau)
        return dict(critic_loss=critic_loss.item(), actor_loss=actor_loss.item(), **metrics,
                    actor_buffer=float(len(self.actor_replay)),
                    is_weight=float(weight.mean()), beta=beta, value=value.mean().item())
