"""The hut.autopilot plugin against its NumPy reference: the largest differences over each
flight schedule of the autopilot tests, on every airframe.

    python scripts/autopilot_agreement.py [--seconds 60] [--json FILE]

Flies each schedule (roll step, speed steps, a 30 deg banked 360, the random soak of
tests/test_autopilot.py) under the plugin (``control.fly.fly(engine="plugin")``) and under the
reference (``engine="reference"``) and prints, per airframe and schedule, the largest absolute
difference in position (m), attitude and air angles (rad), airspeed (m/s) and surface or
throttle commands. tests/test_autopilot_plugin.py holds them under 1e-6 over 60 s.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import hut_mj  # noqa: E402
from control.fly import fly  # noqa: E402
from hut_mj.autopilot import SetpointClippedWarning  # noqa: E402
from hut_mj.outputs import write_json  # noqa: E402
from test_autopilot_plugin import schedules  # noqa: E402

GROUPS = {"position_m": ("x", "y", "z"),
          "angles_rad": ("roll", "pitch", "yaw", "course", "alpha", "beta"),
          "airspeed_m_s": ("airspeed",),
          "commands": ("aileron", "elevator", "rudder", "throttle")}


def measure(seconds: float) -> dict:
    rows = []
    for name in hut_mj.AIRFRAMES:
        for label, schedule in schedules(name).items():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", SetpointClippedWarning)
                ours = fly(name, schedule, seconds, engine="plugin")
                reference = fly(name, schedule, seconds, engine="reference")
            row = dict(airframe=name, schedule=label)
            for group, keys in GROUPS.items():
                row[group] = max(float(np.abs(getattr(ours, k) - getattr(reference, k)).max())
                                 for k in keys)
            row["clipped"] = [ours.clipped, reference.clipped]
            rows.append(row)
            print(f"{name:7} {label:11} " + "  ".join(f"{g} {row[g]:.1e}" for g in GROUPS),
                  flush=True)
    return dict(seconds=seconds, rows=rows,
                largest={g: max(r[g] for r in rows) for g in GROUPS})


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="flight length (default 60)")
    parser.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    args = parser.parse_args()
    if not args.seconds > 0:
        parser.error(f"--seconds must be positive, got {args.seconds}")
    start = time.perf_counter()
    result = measure(args.seconds)
    result["wall_seconds"] = time.perf_counter() - start
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
