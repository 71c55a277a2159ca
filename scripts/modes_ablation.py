"""What drives the mixed mode's result in `hut experiment modes`: the same 90 held-out missions
(15 operators x 6 episodes, scenario seeds 4000-4089) flown in mixed mode two more ways, each
paired with the experiment's autonomous and mixed missions (about 12 minutes here):

* mixed, no operator: every announcement runs when its 5 s window runs out; the cost of
  announcing alone (nobody accepts early, vetoes, heeds an alert or takes a shortcut);
* mixed, the operators, no veto window: announcements run at once; the operators still answer
  alerts, take their shortcuts and direct the aircraft, but cannot stop anything.

Usage: python scripts/modes_ablation.py [OUT_DIR]   (reads docs/data/modes.json, written by
`python scripts/figures.py modes`; default OUT_DIR=out). Prints a table; writes
OUT_DIR/modes/ablation.json.
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from hut_mj.evaluation.stats import paired_stats
from hut_mj.mission.executor import MissionConfig
from hut_mj.mission.modes import crew, design
from hut_mj.mission.run import fly_batch
from hut_mj.outputs import write_json


def main() -> int:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "out") / "modes"
    stored = Path(__file__).resolve().parents[1] / "docs" / "data" / "modes.json"
    if not stored.exists():
        sys.exit(f"{stored} is missing; run `python scripts/figures.py modes` first")
    figures = json.loads(stored.read_text())["result"]
    operators, episodes = len(figures["operators"]), figures["episodes"]
    seed = figures["scenario_seeds"][0]
    people, pairs, seeds = design(operators, episodes, seed)
    assert seeds == [m["seed"] for m in figures["per_mission"]["mixed"]], "modes.json is of another design"
    config = MissionConfig(mode="mixed")
    flown = {
        "mixed, no operator": fly_batch(seeds, config, random_events=True, progress=True),
        "mixed, no veto window": fly_batch(seeds, replace(config, veto_window=0.0), random_events=True,
                                           progress=True, operators=crew(people, pairs, seed)),
    }
    rows = {name: [{"seed": r.seed, "success": r.success, "mission_time": r.mission_time,
                    "missiles_fired": r.missiles_fired, "end": r.end} for r in results]
            for name, results in flown.items()}
    rows.update({mode: figures["per_mission"][mode] for mode in ("autonomous", "mixed")})
    table = {}
    for name, missions in rows.items():
        success = np.array([m["success"] for m in missions], float)
        times = [m["mission_time"] for m in missions if m["success"]]
        table[name] = {"successes": int(success.sum()), "missions": len(missions),
                       "time_successful": float(np.mean(times)) if times else None,
                       "missiles": float(np.mean([m["missiles_fired"] for m in missions]))}
        for base in ("autonomous", "mixed"):
            if base == name:
                continue
            other = rows[base]
            table[name][f"success - {base}"] = paired_stats(
                [float(a["success"]) - float(b["success"]) for a, b in zip(missions, other)])
            table[name][f"time - {base} (both successful)"] = paired_stats(
                [a["mission_time"] - b["mission_time"] for a, b in zip(missions, other) if a["success"] and b["success"]])
    write_json(out / "ablation.json", table)
    for name, t in table.items():
        line = (f"{name:24} {t['successes']:>3}/{t['missions']}  time of successes "
                f"{t['time_successful']:.0f} s  missiles {t['missiles']:.2f}")
        for key in ("success - autonomous", "time - autonomous (both successful)"):
            if key in t:
                p = t[key]
                line += f"  {key}: {p['mean']:+.3f} +- {p['se']:.3f}" + (f" (n={p['n']})" if "time" in key else "")
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
