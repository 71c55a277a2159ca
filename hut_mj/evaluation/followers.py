"""``hut compare followers``: every follower judged on the same seeded flocking episodes.

For each initial-heading condition of the paper ([-90, 90], [-60, 60], [-30, 30] deg: the
``heading90``, ``heading60``, ``heading30`` tasks) and each follower, N episodes seeded
``seed, seed + 1, ...`` (the same for every follower) run as N copies of the batched suite.
Per episode: the averaged reward (mean over decisions), the time inside the ring (fraction of
decisions), and the mean distance error (mean distance outside the ring, m). Reported: mean and
standard deviation over episodes, and for every pair of followers the paired difference on the
same episodes (mean, standard error, episodes ahead), as a table, JSON, and a box plot like the
paper's Fig. 10(c).
"""

from __future__ import annotations

import platform
import time
from importlib import metadata

import mujoco
import numpy as np
from tqdm import tqdm

from hut_mj.evaluation.stats import paired_stats
from hut_mj.policies import resolve
from hut_mj.suite.batched import BatchedEnv

CONDITIONS = ("heading90", "heading60", "heading30")
#: the per-episode figures of ``run_episodes``
METRICS = ("reward", "time_in_ring", "distance_error")


def run_episodes(follower, task: str, episodes: int, seed: int,
                 seeds: list[int] | None = None) -> dict[str, np.ndarray]:
    """Fly ``episodes`` seeded episodes of ``task``; per-episode figures (episodes,).

    ``seeds`` (one per episode) replaces ``seed, seed + 1, ...``: repeated, it flies several
    followers on the same episodes in one batch."""
    env = BatchedEnv("flocking", task, episodes, seeds=seeds, seed=seed)
    step = env.reset()
    follower.reset()
    rewards, inside, error = [], [], []
    for _ in range(env.step_limit):
        step = env.step(follower(step.observation))
        terminal = step.final_observation if step.final_observation is not None else step.observation
        ring_error = terminal["state"].reshape(episodes, -1, 9)[..., 7]
        rewards.append(step.reward)
        inside.append(np.mean(ring_error == 0.0, axis=1))
        error.append(np.mean(np.abs(ring_error), axis=1))
    return dict(reward=np.mean(rewards, axis=0), time_in_ring=np.mean(inside, axis=0),
                distance_error=np.mean(error, axis=0))


def _versions() -> dict[str, str]:
    out = dict(python=platform.python_version(), mujoco=mujoco.__version__,
               numpy=np.__version__)
    for package in ("hut-mj", "casadi", "dm-control"):
        try:
            out[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            out[package] = "not installed"
    return out


def evaluate_unit(spec: str, task: str, episodes: int, seed: int) -> dict:
    """One unit of a sweep (``--ray``): the follower ``spec`` on ``episodes`` episodes of
    ``task``; per-episode figures as lists, and the wall time."""
    t0 = time.perf_counter()
    figures = run_episodes(resolve(spec), task, episodes, seed)
    return dict(figures={k: v.tolist() for k, v in figures.items()},
                wall_seconds=time.perf_counter() - t0)


def compare(followers, episodes: int = 10, seed: int = 0, conditions=CONDITIONS,
            progress: bool = True, ray=None) -> dict:
    """Run every follower (names, ``*.pt`` checkpoints or ``module:factory`` specs, as
    ``hut_mj.policies.resolve`` takes them) on every condition.

    ``ray`` (``hut_mj.scaleout.RayOptions``) runs each (follower, condition) batch of episodes
    as a Ray task; the figures are the serial path's (a batch copy flies as it would alone).

    Returns:
        dict with ``results[follower][condition]`` holding per-episode arrays (as lists) and
        their mean and std, plus the seeds, timing and package versions.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    resolved = {name: resolve(name) for name in followers}  # fail before any episode
    results: dict = {}
    wall = {}
    jobs = [(name, c) for name in resolved for c in conditions]

    def keep(name, condition, figures):
        results.setdefault(name, {})[condition] = {
            key: dict(per_episode=np.asarray(value).tolist(), mean=float(np.mean(value)),
                      std=float(np.std(value))) for key, value in figures.items()}

    if ray is not None:
        from hut_mj.scaleout import Unit, run_units

        units = [Unit(f"{name}/{condition}", evaluate_unit,
                      dict(spec=name, task=condition, episodes=episodes, seed=seed))
                 for name, condition in jobs]
        for (name, condition), out in zip(jobs, run_units(units, ray, progress,
                                                          "compare followers").values()):
            wall[f"{name}/{condition}"] = out["wall_seconds"]
            keep(name, condition, out["figures"])
        jobs = []
    for name, condition in tqdm(jobs, desc="compare followers", disable=not progress or not jobs):
        t0 = time.perf_counter()
        figures = run_episodes(resolved[name], condition, episodes, seed)
        wall[f"{name}/{condition}"] = time.perf_counter() - t0
        keep(name, condition, figures)
    return dict(followers=list(resolved), conditions=list(conditions), episodes=episodes,
                seeds=list(range(seed, seed + episodes)), results=results,
                paired=paired_differences(results, list(resolved), list(conditions)),
                wall_seconds=wall, versions=_versions())


def paired_differences(results: dict, followers: list[str], conditions: list[str]) -> dict:
    """Every pair of followers, in listed order (``"a - b"``), on every condition and metric:
    the mean and standard error of a's figure minus b's on the same episodes, and on how many
    episodes a's is higher and lower. Pairing removes the episode-to-episode swings of
    difficulty, which are larger than most gaps between followers."""
    out = {}
    for i, a in enumerate(followers):
        for b in followers[i + 1:]:
            out[f"{a} - {b}"] = {condition: {metric: _paired(
                results[a][condition][metric]["per_episode"],
                results[b][condition][metric]["per_episode"]) for metric in METRICS}
                for condition in conditions}
    return out


def _paired(a, b) -> dict:
    d = np.asarray(a, float) - np.asarray(b, float)
    return dict(paired_stats(d), higher=int(np.sum(d > 0)), lower=int(np.sum(d < 0)))


def format_table(result: dict) -> str:
    head = (f"{'follower':12} {'condition':10} {'reward mean':>12} {'std':>7} "
            f"{'in ring':>8} {'dist err (m)':>13}")
    lines = [head, "-" * len(head)]
    for name in result["followers"]:
        for condition in result["conditions"]:
            r = result["results"][name][condition]
            lines.append(f"{name:12} {condition:10} {r['reward']['mean']:12.4f} "
                         f"{r['reward']['std']:7.4f} {100 * r['time_in_ring']['mean']:7.1f}% "
                         f"{r['distance_error']['mean']:13.1f}")
    lines.append(f"({result['episodes']} episodes per cell, seeds {result['seeds'][0]}.."
                 f"{result['seeds'][-1]}, the same for every follower)")
    if result.get("paired"):
        width = max(len(pair) for pair in result["paired"])
        lines += ["", "paired difference of the averaged reward on the same episodes: "
                  "mean +- standard error (episodes ahead)",
                  f"{'':{width}} " + " ".join(f"{c:>24}" for c in result["conditions"])]
        for pair, by_condition in result["paired"].items():
            cells = []
            for condition in result["conditions"]:
                r = by_condition[condition]["reward"]
                se = f"{r['se']:.4f}" if r["n"] > 1 else "n/a"
                cells.append(f"{r['mean']:+.4f} +- {se} ({r['higher']:>3})".rjust(24))
            lines.append(f"{pair:{width}} " + " ".join(cells))
    return "\n".join(lines)


def plot(result: dict, path) -> None:
    """Box plot of the averaged episode reward per follower and condition (Fig. 10c style)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hut_mj.outputs import save_figure

    names, conditions = result["followers"], result["conditions"]
    fig, ax = plt.subplots(figsize=(2.2 + 1.6 * len(conditions) * len(names) / 2, 4.5))
    width = 0.8 / len(names)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, name in enumerate(names):
        data = [result["results"][name][c]["reward"]["per_episode"] for c in conditions]
        positions = np.arange(len(conditions)) + (i - (len(names) - 1) / 2) * width
        box = ax.boxplot(data, positions=positions, widths=width * 0.9, patch_artist=True,
                         manage_ticks=False)
        for patch in box["boxes"]:
            patch.set_facecolor(colours[i % len(colours)])
            patch.set_alpha(0.75)
        ax.plot([], [], "s", color=colours[i % len(colours)], label=name)
    labels = {"heading90": "[-90, +90]", "heading60": "[-60, +60]", "heading30": "[-30, +30]"}
    ax.set_xticks(np.arange(len(conditions)), [labels.get(c, c) for c in conditions])
    ax.set(xlabel="initial heading difference (deg)", ylabel="averaged episode reward",
           title=f"flocking followers ({result['episodes']} seeded episodes each)")
    ax.grid(alpha=0.3, axis="y")
    ax.legend()
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
