"""Planners side by side on seeded ``pathplan/navigate`` episodes, and their table.

``evaluate`` (``hut_mj.suite.scoring.evaluate_pathplan``, below the learning layer because
D3QN's training validates with it) flies N seeded episodes as N copies of ``BatchedEnv`` and
scores each copy's first episode: arrival / shot down / time-out, threat exposure (integral of
Ts at the UAV, s), time in radar and in SAM coverage (s), path length (m) and decisions;
``compare`` does that for several policies on the same seeds and ``format_table`` prints the
result.
"""

from __future__ import annotations

from hut_mj.suite.scoring import PATHPLAN_FIGURES as FIGURES  # noqa: F401
from hut_mj.suite.scoring import check_count, check_policy
from hut_mj.suite.scoring import evaluate_pathplan as evaluate


def compare(policies: dict, episodes: int = 20, seed: int = 0, task_kwargs=None,
            progress: bool = False) -> dict:
    """``evaluate`` every policy on the same seeded episodes.

    Args:
        policies: name -> policy (at least one).
        episodes, seed, task_kwargs, progress: as for ``evaluate``.

    Returns:
        dict with ``policies`` (the names, in order), ``episodes``, ``seeds``, ``task_kwargs``
        and ``results[name]`` (that policy's ``evaluate`` dict).
    """
    if not isinstance(policies, dict) or not policies:
        raise ValueError("policies must be a non-empty dict of name -> policy")
    episodes = check_count("episodes", episodes, 1)
    seed = check_count("seed", seed, 0)
    for name, policy in policies.items():  # fail before any episode
        check_policy(policy, f"policy {name!r}")
    results = {name: evaluate(policy, episodes, seed, task_kwargs, progress)
               for name, policy in policies.items()}
    return dict(policies=list(policies), episodes=episodes,
                seeds=list(range(seed, seed + episodes)), task_kwargs=dict(task_kwargs or {}),
                results=results)


def format_table(result: dict) -> str:
    """A plain-text table of a ``compare`` result (or of one ``evaluate`` result)."""
    if "summary" in result:  # one evaluate() result
        result = dict(policies=["policy"], episodes=result["episodes"], seeds=result["seeds"],
                      results={"policy": result})
    head = (f"{'policy':12} {'success':>8} {'shot':>6} {'timeout':>8} {'exposure (s)':>13} "
            f"{'std':>6} {'radar (s)':>10} {'SAM (s)':>8} {'path (m)':>9} {'decisions':>10} "
            f"{'wall (s)':>9}")
    lines = [head, "-" * len(head)]
    for name in result["policies"]:
        r = result["results"][name]
        s = r["summary"]
        lines.append(f"{name:12} {100 * s['success_rate']:7.1f}% {100 * s['shot_down_rate']:5.1f}%"
                     f" {100 * s['timed_out_rate']:7.1f}% {s['threat_exposure']['mean']:13.2f} "
                     f"{s['threat_exposure']['std']:6.2f} {s['radar_time']['mean']:10.1f} "
                     f"{s['sam_time']['mean']:8.1f} {s['path_length']['mean']:9.0f} "
                     f"{s['decisions']['mean']:10.1f} {r['wall_seconds']:9.1f}")
    lines.append(f"({result['episodes']} episodes per policy, seeds {result['seeds'][0]}.."
                 f"{result['seeds'][-1]}, the same for every policy; means over episodes)")
    return "\n".join(lines)
