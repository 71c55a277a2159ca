"""Policies by name for every suite: the scripted ``random`` and ``heuristic`` (what a user
watches first), and, per domain, the ones that live in ``control/`` and ``rl/``: any flocking
follower (``mpc``, ``greedy``, ``imitation``, the shipped ``cacer`` and ``ddpg``, a ``*.pt``
checkpoint), and the pathplan planners (the shipped ``d3qn``, ``astar``, ``straight``).

A policy is ``policy(observation) -> action`` for one copy, made by ``make(name, domain,
action_spec, seed)``.
"""

from __future__ import annotations

import math

import numpy as np
from dm_env import specs

from hut_mj.suite import flocking, mission

POLICIES = ("random", "heuristic")


def _random(spec, seed):
    random = np.random.RandomState(seed)

    def policy(observation):
        if isinstance(spec, specs.DiscreteArray):
            return random.randint(spec.num_values)
        return random.uniform(spec.minimum, spec.maximum)
    return policy


def _pursue_leader(observation):
    """Each follower turns towards the leader (roll > 0 turns right, so a leader on the left
    asks for negative roll) and speeds up with the distance beyond the ring's middle."""
    state = observation["state"].reshape(-1, 9)
    out = []
    for forward, left, _, _, _, _, leader_speed, _, _ in state:
        bearing = math.atan2(left, forward)
        distance = math.hypot(forward, left)
        roll = float(np.clip(-1.2 * bearing, -flocking.MAX_ROLL, flocking.MAX_ROLL))
        gap = distance - 0.5 * sum(flocking.RING)
        speed = leader_speed + float(np.clip(0.08 * gap * math.cos(bearing), -6.0, 4.0))
        out += [roll, speed]
    return np.array(out)


def _to_destination(observation):
    left = observation["state"][1]
    return 0 if left > 30 else (2 if left < -30 else 1)


def _visit_task_locations(observation):
    """Aircraft j flies to task location j mod 4 at 500 m and fires at a living critical
    target within 2.5 km."""
    aircraft, units = observation["aircraft"], observation["units"]
    locations = observation["task_locations"]
    action = []
    for j, (x, y, _, course, _, _, alive, missiles, _) in enumerate(aircraft):
        tx, ty = locations[j % len(locations)]
        error = (math.atan2(ty - y, tx - x) - course + math.pi) % (2 * math.pi) - math.pi
        fire = -1
        for u in np.flatnonzero((units[:, 2] == mission.TARGET) & (units[:, 3] > 0)):
            if missiles > 0 and math.hypot(units[u, 0] - x, units[u, 1] - y) < 2500:
                fire = int(u)
        action += [float(np.clip(-0.8 * error, -0.6, 0.6)), mission.TEAM_SPEED, 500.0, fire]
    return np.array(action)


_HEURISTICS = {"flocking": _pursue_leader, "pathplan": _to_destination,
               "mission": _visit_task_locations}


def make(name: str, domain: str, action_spec, seed: int = 0):
    """The named policy for ``domain``.

    Raises:
        ValueError: an unknown policy (the message lists them).
    """
    if name == "random":
        return _random(action_spec, seed)
    if name == "heuristic":
        return _HEURISTICS[domain]
    if domain == "flocking":
        from control.followers import FOLLOWERS, resolve

        if name in FOLLOWERS or name.endswith(".pt") or ":" in name:
            return resolve(name)
        extra = sorted(FOLLOWERS)
    elif domain == "pathplan":
        if name in PATHPLAN_POLICIES or name.endswith(".pt"):
            return _pathplan_policy(name)
        extra = list(PATHPLAN_POLICIES)
    else:
        extra = []
    raise ValueError(f"unknown policy {name!r} for {domain}; choose one of "
                     f"{', '.join(list(POLICIES) + extra)}")


PATHPLAN_POLICIES = ("d3qn", "astar", "straight")


def _pathplan_policy(name: str):
    from control import paths

    if name == "astar":
        return paths.AStar()
    if name == "straight":
        return paths.StraightLine()
    from rl.policies import planner

    return planner(name)
