"""How fast the console can fly a mission on this machine: the wall-clock cost of one decision
(flight, executor, steering, the page's state and the session log), without and with the meshcat
3D view, measured side by side on the same mission. The fastest speed the console keeps up with
is 1 s of mission time divided by it.

    python scripts/console_pace.py [--seed 0] [--seconds 200] [--json FILE]
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time

import numpy as np

from hut_mj.console.session import ConsoleSession
from hut_mj.mission.executor import MissionConfig
from hut_mj.outputs import file_problem, write_json


def pace(seed: int, seconds: int, view_3d: bool) -> np.ndarray:
    with tempfile.TemporaryDirectory() as out:
        session = ConsoleSession(seed, MissionConfig(mode="mixed"), speed=math.inf, out=out, view_3d=view_3d)
        costs = []
        for _ in range(seconds):
            start = time.perf_counter()
            if not session.step():
                break
            costs.append(time.perf_counter() - start)
        session.stop()
    return np.array(costs[1:])  # the first decision makes the plan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--seconds", type=int, default=200, help="mission seconds to fly")
    parser.add_argument("--json", metavar="FILE.json", help="also write the figures as JSON")
    args = parser.parse_args()
    if args.seconds < 2:
        parser.error("--seconds must be at least 2 (the first decision makes the plan)")
    if args.json and (problem := file_problem(args.json, (".json",))):
        parser.error(f"--json: {problem}")
    rows = []
    for view_3d in (False, True):
        costs = pace(args.seed, args.seconds, view_3d)
        rows.append((view_3d, costs))
    print(f"mission {args.seed}, {args.seconds} decisions (1 s of mission time each), mixed mode")
    print(f"{'3D view':>8} {'median ms':>10} {'p90 ms':>8} {'max ms':>8} {'fastest x':>10}")
    for view_3d, costs in rows:
        median = float(np.median(costs))
        print(f"{'on' if view_3d else 'off':>8} {1000 * median:10.1f} {1000 * np.percentile(costs, 90):8.1f} "
              f"{1000 * costs.max():8.1f} {1.0 / median:10.1f}")
    print(f"3D view costs x{np.median(rows[1][1]) / np.median(rows[0][1]):.2f} a decision")
    if args.json:
        figures = {"seed": args.seed, "decisions": args.seconds, "mode": "mixed"}
        for view_3d, costs in rows:
            median = float(np.median(costs))
            figures["with_3d" if view_3d else "without_3d"] = {
                "median_ms": 1000 * median, "p90_ms": float(1000 * np.percentile(costs, 90)),
                "max_ms": float(1000 * costs.max()), "fastest": 1.0 / median}
        write_json(args.json, figures)


if __name__ == "__main__":
    main()
