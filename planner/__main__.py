"""``python -m planner plan ...`` and ``python -m planner bench ...``."""

from __future__ import annotations

import sys

from planner.cli import bench_main, plan_main

USAGE = "usage: python -m planner {plan,bench} [options]   (see: python -m planner plan --help)"


def main(argv: list[str]) -> int:
    """Dispatch to ``plan`` or ``bench``.

    Args:
        argv: Command-line arguments without the program name.

    Returns:
        Exit status.
    """
    if not argv or argv[0] in ("-h", "--help"):
        print(USAGE)
        return 0 if argv else 2
    command, rest = argv[0], argv[1:]
    if command == "plan":
        return plan_main(rest)
    if command == "bench":
        if rest[:1] == ["planner"]:
            rest = rest[1:]
        return bench_main(rest)
    print(f"unknown command {command!r}; {USAGE}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
