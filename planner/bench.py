"""Benchmark: the HUT domain at several team sizes, next to GTPyhop on the same decomposition.

For every team size the same problem is solved, in the same run, by

* **ours**: the full planner (action costs plus the HUT social rules, branch and bound within
  the node bound),
* **ours, first plan**: our search in declaration order without social rules, stopping at the
  first plan: the very search GTPyhop performs (the plans are checked to be identical),
* **GTPyhop** (``gtpyhop-core``) on the mechanical translation of the decomposition
  (:mod:`planner.gtpyhop_bridge`).

GTPyhop runs our domain's own condition and effect code through the bridge, so "same plan"
shows that the two searches take the same decompositions in the same order; it is not a second,
independently written reading of the domain.

Times are medians over repeats of the search alone (problem construction and GTPyhop's domain
translation are excluded); nodes are tasks processed (decompositions plus actions tried).

The problems come from the caller (``problem_for(size)``): ``hut bench planner`` builds them
from the mission suite's scenario (``hut_mj.mission.world``), since the planner itself holds no
scenario or threat model.
"""

from __future__ import annotations

import platform
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

from planner.gtpyhop_bridge import solve_with_gtpyhop
from planner.hut import hut_social_rules
from planner.problem import Problem
from planner.search import Planner, SearchConfig
from planner.social import SocialRules


@dataclass
class BenchConfig:
    """What to benchmark.

    Attributes:
        sizes: Team sizes (multiples of 5).
        repeats: Repeats per measurement (the median is reported).
        max_nodes: Node bound of the full planner.
    """

    sizes: Sequence[int] = (5, 10, 20)
    repeats: int = 5
    max_nodes: int = field(default_factory=lambda: SearchConfig().max_nodes or 100_000)


def _median_run(run, repeats: int) -> tuple[float, list[float], Any]:
    seconds = []
    result = None
    for _ in range(repeats):
        started = time.perf_counter()
        result = run()
        seconds.append(time.perf_counter() - started)
    return statistics.median(seconds), seconds, result


def bench_size(size: int, config: BenchConfig, problem_for: Callable[[int], Problem]) -> dict[str, Any]:
    """Benchmark one team size.

    Args:
        size: Number of aircraft.
        config: Benchmark configuration.
        problem_for: Builds the HUT problem of a team size.

    Returns:
        JSON-ready measurements for this size.
    """
    problem = problem_for(size)
    full_config = SearchConfig(social=hut_social_rules(), max_nodes=config.max_nodes)
    first_config = SearchConfig(social=SocialRules.none(), optimise=False, max_nodes=None)
    full_planner = Planner(problem, full_config)
    first_planner = Planner(problem, first_config)
    ours_s, ours_all, ours = _median_run(full_planner.plan, config.repeats)
    first_s, first_all, first = _median_run(first_planner.plan, config.repeats)
    gt_runs = [solve_with_gtpyhop(problem) for _ in range(config.repeats)]
    gt_s = statistics.median(run.seconds for run in gt_runs)
    gt = gt_runs[-1]
    first_sequence = [(a.name, *a.args) for a in first.best.actions]
    return {
        "aircraft": size,
        "task_locations": len(problem.schema().static[("Mission", "locations")]),
        "targets": len(problem.schema().by_type["Target"]),
        "ours": {
            "seconds": ours_s,
            "seconds_all": ours_all,
            "nodes": ours.stats.nodes_expanded,
            "proved_optimal": ours.optimal,
            "limit_reached": ours.stats.limit_reached,
            "fallback_first_plan": ours.stats.fallback_first_plan,
            "cost": ours.best.cost.total,
            "actions": len(ours.best.actions),
            "makespan": ours.best.makespan,
        },
        "ours_first_plan": {
            "seconds": first_s,
            "seconds_all": first_all,
            "nodes": first.stats.nodes_expanded,
            "cost_without_social_rules": first.best.cost.total,
            "actions": len(first.best.actions),
        },
        "gtpyhop": {
            "seconds": gt_s,
            "seconds_all": [run.seconds for run in gt_runs],
            "nodes": gt.nodes,
            "actions": None if gt.plan is None else len(gt.plan),
            "methods_declared": gt.methods_declared,
        },
        "same_plan_as_gtpyhop": gt.plan == first_sequence,
        "ratio": ours_s / gt_s,
        "ratio_same_search": first_s / gt_s,
    }


def run_benchmark(config: BenchConfig, problem_for: Callable[[int], Problem]) -> dict[str, Any]:
    """Run the benchmark for every size.

    Args:
        config: Benchmark configuration.
        problem_for: Builds the HUT problem of a team size.

    Returns:
        JSON-ready report with per-size rows and the goals checked.
    """
    rows = [bench_size(size, config, problem_for) for size in config.sizes]
    five = next((row for row in rows if row["aircraft"] == 5), None)
    try:
        gtpyhop_version = metadata.version("gtpyhop-core")
    except metadata.PackageNotFoundError:  # pragma: no cover - imported some other way
        gtpyhop_version = None
    return {
        "benchmark": "planner",
        "domain": "hut",
        "repeats": config.repeats,
        "max_nodes": config.max_nodes,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "gtpyhop_core": gtpyhop_version,
        "sizes": rows,
        "goals": {
            "ratio_same_search_le_1": all(row["ratio_same_search"] <= 1.0 for row in rows),
            "ratio_full_le_1": all(row["ratio"] <= 1.0 for row in rows),
            "five_aircraft_under_1s": None if five is None else five["ours"]["seconds"] < 1.0,
        },
    }


def format_table(report: dict[str, Any]) -> str:
    """Render the report as a text table.

    Args:
        report: Output of :func:`run_benchmark`.

    Returns:
        The table.
    """
    header = (
        f"{'aircraft':>8} | {'ours ms':>9} {'nodes':>7} {'proved':>6} {'cost':>8} | "
        f"{'first ms':>8} {'nodes':>6} | {'GTPyhop ms':>10} {'nodes':>6} | {'ratio':>7} {'same-search':>11} {'same plan':>9}"
    )
    lines = [
        "HUT planner benchmark (median of %d repeats; ours: cost + social rules, B&B, max_nodes=%d)"
        % (report["repeats"], report["max_nodes"]),
        header,
        "-" * len(header),
    ]
    for row in report["sizes"]:
        ours, first, gt = row["ours"], row["ours_first_plan"], row["gtpyhop"]
        lines.append(
            f"{row['aircraft']:>8} | {ours['seconds'] * 1e3:>9.1f} {ours['nodes']:>7} {str(ours['proved_optimal']):>6} "
            f"{ours['cost']:>8.2f} | {first['seconds'] * 1e3:>8.2f} {first['nodes']:>6} | "
            f"{gt['seconds'] * 1e3:>10.2f} {gt['nodes']:>6} | {row['ratio']:>7.2f} {row['ratio_same_search']:>11.2f} "
            f"{str(row['same_plan_as_gtpyhop']):>9}"
        )
    goals = report["goals"]
    lines.append("")
    lines.append(
        "goals: same-search ratio <= 1: %s; full-planner ratio <= 1: %s; 5 aircraft under 1 s: %s"
        % (goals["ratio_same_search_le_1"], goals["ratio_full_le_1"], goals["five_aircraft_under_1s"])
    )
    lines.append("same plan: GTPyhop runs our conditions and effects (planner.gtpyhop_bridge), so this "
                 "checks search order, not the domain's meaning")
    return "\n".join(lines)
