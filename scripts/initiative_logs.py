"""The missions of one cell of the initiative sweep (``scripts/initiative.py --parts sweep``),
flown again with their logs: each mission's end, what its operator did, and the MAV's last
messages where it was lost.

    python scripts/initiative_logs.py --coverage 0 --errors 2 [--mode mixed]
        [--operators 4 --episodes 2] [--last 12]

The sweep's own design (seeds from ``initiative.SWEEP_SEED``, the same population and crew,
the team's evaluation of commands), so the outcomes are the sweep cell's.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "scripts")]

from initiative import SWEEP_SEED  # noqa: E402

from hut_mj.mission.executor import MissionConfig  # noqa: E402
from hut_mj.mission.modes import crew, design  # noqa: E402
from hut_mj.mission.operators import Mechanisms  # noqa: E402
from hut_mj.mission.picture import PictureConfig  # noqa: E402
from hut_mj.mission.run import fly_batch  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--coverage", type=float, required=True, help="the pilot's feed coverage, 0-1")
    parser.add_argument("--errors", type=float, required=True, help="the picture's error scale, >= 0")
    parser.add_argument("--mode", choices=("mixed", "autonomous"), default="mixed")
    parser.add_argument("--operators", type=int, default=4, help="as the sweep (default 4)")
    parser.add_argument("--episodes", type=int, default=2, help="as the sweep (default 2)")
    parser.add_argument("--last", type=int, default=12, help="the MAV's last messages shown where it was lost")
    args = parser.parse_args(argv)
    if not 0.0 <= args.coverage <= 1.0 or args.errors < 0.0:
        parser.error(f"--coverage must be in [0, 1] and --errors >= 0, got {args.coverage:g} and {args.errors:g}")
    if args.operators < 1 or args.episodes < 1 or args.last < 0:
        parser.error("--operators and --episodes must be >= 1, --last >= 0")
    people, pairs, seeds = design(args.operators, args.episodes, SWEEP_SEED)
    team = crew(people, pairs, SWEEP_SEED, Mechanisms())
    config = MissionConfig(evaluate=("command",), picture=PictureConfig(error_scale=args.errors, coverage=args.coverage))
    for seed, (o, _), person in zip(seeds, pairs, team):
        result = fly_batch([seed], config, random_events=True, operators=[person], modes=[args.mode])[0]
        did = {k: v for k, v in getattr(person, "stats", {}).items() if v}
        print(f"seed {seed} ({people[o].name}): {result.end} at {result.mission_time:.0f} s, lost {result.lost or 'none'}; "
              f"the operator: {did}", flush=True)
        if "MAV" in result.lost:
            for m in [m for m in result.run.log if m.agent == "MAV" or "MAV" in str(m.text)][-args.last:]:
                print(f"    {m.time:5.0f} s  {m.kind:10s} {m.agent:10s} {str(m.text)[:140]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
