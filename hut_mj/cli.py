"""The ``hut`` command line.

    hut demo [--plot FILE.png] [--json FILE]   fly the three airframes, report and plot
    hut bench physics [--json]                  physics throughput with/without the plugin
    hut build-plugin [--force]                  (re)build the hut.aero plugin, print its path
"""

from __future__ import annotations

import argparse
import json
import sys


def _demo(args: argparse.Namespace) -> int:
    from hut_mj import demo
    from hut_mj.outputs import write_json

    result = demo.run(duration=args.duration, bank_deg=args.bank)
    print(demo.format_table(result))
    if args.plot:
        demo.plot(result, args.plot)
        print(f"plot written to {args.plot}")
    if args.json:
        write_json(args.json, result["airframes"])
        print(f"figures written to {args.json}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    if args.target == "physics":
        from hut_mj import bench

        result = bench.physics(nsim=args.nsim, repeats=args.repeats, quick=args.quick)
        print(json.dumps(result, indent=2) if args.json else bench.format_physics(result))
        return 0
    raise AssertionError(args.target)


def _build_plugin(args: argparse.Namespace) -> int:
    from hut_mj.aero import build

    print(build.build(force=args.force))
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hut", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    demo = sub.add_parser("demo", help="fly the three airframes and compare with flight mechanics")
    demo.add_argument("--plot", metavar="FILE.png", help="write a plot of the flights")
    demo.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    demo.add_argument("--duration", type=float, default=60.0, help="level-flight seconds")
    demo.add_argument("--bank", type=float, default=30.0, help="turn bank angle, degrees")
    demo.set_defaults(run=_demo)

    bench = sub.add_parser("bench", help="benchmarks")
    bench.add_argument("target", choices=["physics"], help="what to benchmark")
    bench.add_argument("--json", action="store_true", help="print JSON instead of a table")
    bench.add_argument("--nsim", type=int, default=256, help="simulations in the batch")
    bench.add_argument("--repeats", type=int, default=7, help="timed repeats (median)")
    bench.add_argument("--quick", action="store_true", help="tiny runs, for smoke tests")
    bench.set_defaults(run=_bench)

    build = sub.add_parser("build-plugin", help="build the hut.aero MuJoCo plugin")
    build.add_argument("--force", action="store_true", help="rebuild even if cached")
    build.set_defaults(run=_build_plugin)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError) as error:
        print(f"hut: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
