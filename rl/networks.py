"""The networks of the paper's learners (torch).

Flocking (sec. 5.1): actor and critic are MLPs 512-512-256 with ReLU after each hidden layer;
the actor ends in tanh (actions normalised to [-1, 1], scaled to the task's bounds by
``rl.flocking.ActionScale``); CACER's critic estimates V(s), DDPG's Q(s, a), both with a linear
output. Path planning (sec. 5.2): a dueling Q network over the 84 x 84 x 12 situation-map stack,
four conv layers and two fully connected layers per stream.
"""

from __future__ import annotations

import copy

import torch
from torch import nn

HIDDEN = (512, 512, 256)


def mlp(inputs: int, outputs: int, hidden=HIDDEN) -> nn.Sequential:
    """Linear layers of widths ``hidden`` with ReLU after each, then a linear output."""
    layers: list[nn.Module] = []
    width = inputs
    for size in hidden:
        layers += [nn.Linear(width, size), nn.ReLU()]
        width = size
    layers.append(nn.Linear(width, outputs))
    return nn.Sequential(*layers)


class Actor(nn.Module):
    """Deterministic policy: observation features -> normalised action in [-1, 1]."""

    def __init__(self, observation_size: int, action_size: int, hidden=HIDDEN):
        super().__init__()
        self.net = mlp(observation_size, action_size, hidden)

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.net(observation))


class ValueCritic(nn.Module):
    """V(s), linear output (CACER)."""

    def __init__(self, observation_size: int, hidden=HIDDEN):
        super().__init__()
        self.net = mlp(observation_size, 1, hidden)

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        return self.net(observation).squeeze(-1)


class QCritic(nn.Module):
    """Q(s, a) on the concatenated observation and normalised action (DDPG)."""

    def __init__(self, observation_size: int, action_size: int, hidden=HIDDEN):
        super().__init__()
        self.net = mlp(observation_size + action_size, 1, hidden)

    def forward(self, observation: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([observation, action], dim=-1)).squeeze(-1)


class DuelingQNetwork(nn.Module):
    """Dueling Q network: Q(s, .) = V(s) + A(s, .) - mean A(s, .).

    The trunk is four conv layers over the (12, 84, 84) situation stack (scaled to [0, 1]);
    its features, concatenated with the task's low-dimensional state features (destination in
    the body frame, roll, speed, threat here: our addition, so the network need not read the
    aircraft's heading off a map in which it moves under a pixel per decision), feed the two
    streams of two fully connected layers each.

    Args:
        channels: input channels (12: four RGB maps).
        state_size: low-dimensional features (0 for the map alone).
        actions: discrete actions (3 rolls).
        stream_width: hidden width of each stream.
    """

    def __init__(self, channels: int, state_size: int, actions: int, stream_width: int = 256,
                 map_size: int = 84):
        super().__init__()
        self.trunk = nn.Sequential(
            nn.Conv2d(channels, 32, 8, stride=4), nn.ReLU(),
            nn.Conv2d(32, 64, 4, stride=2), nn.ReLU(),
            nn.Conv2d(64, 64, 3, stride=1), nn.ReLU(),
            nn.Conv2d(64, 64, 3, stride=1), nn.ReLU(),
            nn.Flatten())
        with torch.no_grad():
            features = self.trunk(torch.zeros(1, channels, map_size, map_size)).shape[1]
        width = features + state_size
        self.value = nn.Sequential(nn.Linear(width, stream_width), nn.ReLU(),
                                   nn.Linear(stream_width, 1))
        self.advantage = nn.Sequential(nn.Linear(width, stream_width), nn.ReLU(),
                                       nn.Linear(stream_width, actions))

    def forward(self, maps: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
        """Q values (B, actions) from uint8 maps (B, H, W, C) and state features (B, S)."""
        # convert (always a copy, so a float input is never scaled in place), scale in place,
        # then view as NCHW with channels-last strides: 5x cheaper than permuting first
        x = maps.to(torch.float32, copy=True).mul_(1.0 / 255.0).permute(0, 3, 1, 2)
        features = torch.cat([self.trunk(x), state], dim=-1)
        advantage = self.advantage(features)
        return self.value(features) + advantage - advantage.mean(dim=-1, keepdim=True)


def target_copy(module: nn.Module) -> nn.Module:
    """A frozen copy of ``module`` (no gradients), for a target network or a running mean."""
    return copy.deepcopy(module).requires_grad_(False)


def soft_update(target: nn.Module, source: nn.Module, tau: float) -> None:
    """Polyak averaging: target <- (1 - tau) target + tau source."""
    with torch.no_grad():
        for t, s in zip(target.parameters(), source.parameters()):
            t.lerp_(s, tau)
