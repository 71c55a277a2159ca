"""Scoring a policy on seeded episodes of a suite task, the figures every caller shares.

``evaluate_pathplan`` flies N seeded ``pathplan/navigate`` episodes as N copies of
``BatchedEnv`` and scores each copy's first episode: arrival / shot down / time-out, threat
exposure (integral of Ts at the UAV, s), time in radar and in SAM coverage (s), path length (m)
and decisions. It lives with the suites, below the learning layer, because D3QN's training
validates its candidates with it (``rl.train.PolicySelector``); the comparison of several
policies, its table and the experiments are applications (``hut_mj.evaluation``). See
docs/architecture.md.
"""

from __future__ import annotations

import time

import numpy as np

from hut_mj.suite import pathplan
from hut_mj.suite.batched import BatchedEnv

PATHPLAN_FIGURES = ("arrived", "shot_down", "timed_out", "threat_exposure", "radar_time",
                    "sam_time", "path_length", "decisions", "episode_return")


def check_count(name: str, value, minimum: int) -> int:
    """``value`` as an int, checked to be an integer >= ``minimum`` (not a bool)."""
    try:
        ok = not isinstance(value, bool) and int(value) == value and value >= minimum
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def check_policy(policy, name: str = "policy") -> None:
    """Raise ValueError unless ``policy`` has ``reset()`` and ``__call__``."""
    if not callable(policy) or not callable(getattr(policy, "reset", None)):
        raise ValueError(f"{name} must have reset() and __call__(observation), got {policy!r}")


def evaluate_pathplan(policy, episodes: int, seed: int, task_kwargs=None,
                      progress: bool = False, nthread: int = 0) -> dict:
    """Score ``policy`` on ``episodes`` seeded ``pathplan/navigate`` episodes.

    The episodes, seeded ``seed .. seed + episodes - 1``, run as the copies of one
    ``BatchedEnv``; each copy counts for its first episode only (the env auto-resets a copy
    that ends, and that copy is stepped on, but ignored, until every copy has ended once).
    Per episode:

      - ``arrived``: the last reward holds the +10 arrival bonus (``pathplan.ARRIVAL_REWARD``;
        the zone penalties are at most -4, so a last reward above 10 - 4 - 1 is arrival);
      - ``shot_down``: ended by the task (discount 0) without arrival;
      - ``timed_out``: ended by the time limit (discount 1); exactly one of the three holds;
      - ``threat_exposure`` (s): sum over decisions of Ts at the UAV after the decision times
        the decision interval (the Ts the shoot-down draw used; the terminal observation for
        the last decision);
      - ``radar_time`` / ``sam_time`` (s): decisions rewarded -2 (inside a radar range only)
        / -4 (inside a SAM kill zone), times the interval, with the arrival bonus removed;
      - ``path_length`` (m): airspeed integrated over the episode (trapezoid rule per
        decision). [design] With no wind and altitude held that is the ground track, and it
        needs nothing the observation lacks (the world positions of a copy that ended are
        already those of its next episode);
      - ``decisions`` and ``episode_return`` (sum of rewards).

    Args:
        policy: ``reset()`` + ``__call__(batched observation) -> (N,) actions``; it always
            sees all N copies.
        episodes: number of episodes (>= 1).
        seed: first seed (integer >= 0).
        task_kwargs: ``PathPlan`` keyword arguments (distance, radars, sams).
        progress: show a progress bar over decisions.
        nthread: MuJoCo batch threads (0: all cores).

    Returns:
        dict: ``per_episode`` (figure -> list, one per episode), ``summary`` (success_rate,
        shot_down_rate, timed_out_rate and, for every numeric figure, its mean and std), the
        seeds, task_kwargs, decision interval and ``wall_seconds``.
    """
    episodes = check_count("episodes", episodes, 1)
    seed = check_count("seed", seed, 0)
    check_policy(policy)
    if task_kwargs is not None and not isinstance(task_kwargs, dict):
        raise ValueError(f"task_kwargs must be a dict or None, got {task_kwargs!r}")
    t0 = time.perf_counter()
    env = BatchedEnv("pathplan", "navigate", episodes, seed=seed, task_kwargs=task_kwargs,
                     nthread=nthread)
    dt = env.core.decision_interval
    step = env.reset()
    policy.reset()
    active = np.ones(episodes, bool)
    figures = {name: np.zeros(episodes, bool if name in PATHPLAN_FIGURES[:3] else float)
               for name in PATHPLAN_FIGURES}
    speed = step.observation["state"][:, 4].copy()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=env.step_limit, desc="evaluate pathplan")
    while active.any():
        actions = np.asarray(policy(step.observation)).reshape(episodes)
        step = env.step(actions)
        last = step.last()
        after = step.observation["state"]
        if step.final_observation is not None:
            after = np.where(last[:, None], step.final_observation["state"], after)
        reward = step.reward
        arrived = last & (reward > pathplan.ARRIVAL_REWARD + pathplan.SAM_REWARD - 1.0)
        penalty = reward - np.where(arrived, pathplan.ARRIVAL_REWARD, 0.0)
        on = active
        figures["threat_exposure"][on] += after[on, 5] * dt
        figures["radar_time"][on] += np.isclose(penalty, pathplan.RADAR_REWARD)[on] * dt
        figures["sam_time"][on] += np.isclose(penalty, pathplan.SAM_REWARD)[on] * dt
        figures["path_length"][on] += 0.5 * (speed + after[:, 4])[on] * dt
        figures["decisions"][on] += 1
        figures["episode_return"][on] += reward[on]
        done = on & last
        figures["arrived"][done] = arrived[done]
        figures["shot_down"][done] = ~arrived[done] & (step.discount[done] == 0.0)
        figures["timed_out"][done] = ~arrived[done] & (step.discount[done] != 0.0)
        active &= ~last
        speed = step.observation["state"][:, 4].copy()  # fresh episodes start from here
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    per_episode = {name: (value.astype(int).tolist() if name == "decisions"
                          else value.tolist()) for name, value in figures.items()}
    summary = dict(success_rate=float(figures["arrived"].mean()),
                   shot_down_rate=float(figures["shot_down"].mean()),
                   timed_out_rate=float(figures["timed_out"].mean()))
    for name in PATHPLAN_FIGURES[3:]:
        summary[name] = dict(mean=float(figures[name].mean()), std=float(figures[name].std()))
    return dict(episodes=episodes, seeds=list(range(seed, seed + episodes)),
                task_kwargs=dict(task_kwargs or {}), decision_interval=dt,
                per_episode=per_episode, summary=summary,
                wall_seconds=time.perf_counter() - t0)
