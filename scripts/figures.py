"""Regenerate the figures and tables of README.md and docs/ from the commands that produce them.

Every quoted table lives between markers in the Markdown::

    <!-- figure: NAME/BLOCK -->
    ...written by this script...
    <!-- /figure -->

Each figure ``NAME`` has one command (a ``hut`` command or a script of ``scripts/``). Running a
figure runs its command, keeps the JSON it wrote in ``docs/data/NAME.json`` (with the command,
its wall time, the date, the commit and the versions), copies its plots to ``docs/figures/``,
and rewrites every block of that figure from the JSON. A table therefore cannot drift from what
the code gives: ``tests/test_figures.py`` checks that every block is what its JSON renders to.

    python scripts/figures.py --list               # the figures, their commands, how long each took
    python scripts/figures.py bench modes          # run these and rewrite their blocks
    python scripts/figures.py bench --bench-only planner   # rerun one benchmark, keep the others
    python scripts/figures.py --all [--skip-long]  # every figure (--skip-long: those under 10 min)
    python scripts/figures.py --render             # rewrite every block from the stored JSON
    python scripts/figures.py --check              # exit 1 naming each block that differs
    python scripts/figures.py modes --from-dir OUT --took 1020   # adopt a run made by hand into OUT

Learning curves (``hut experiment learning-curves``) train 6 networks from scratch, hours on
this machine; they are registered like the rest, so ``python scripts/figures.py
learning-curves`` regenerates them. ``learning-curves-dper`` trains its 15 runs into ``runs/``
(or reuses those there: about 3 core-hours here); ``dper-followers`` flies three of them, and
``dper-alpha`` pairs its runs with the CACER and CACER-DPER runs of the same seeds there (it
trains, in the same layout, those of the seeds the curves lack), so both run after it.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "scripts")]

from bench_all import commit  # noqa: E402
from hut_mj.outputs import write_atomic, write_json  # noqa: E402

DATA = ROOT / "docs" / "data"
FIGURES = ROOT / "docs" / "figures"
#: the Markdown files that may hold blocks
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
MARKER = re.compile(r"<!-- figure: (?P<name>[\w-]+)/(?P<block>[\w-]+) -->\n(?P<body>.*?)<!-- /figure -->",
                    re.S)
LONG_S = 600.0


from figure_tables import (  # noqa: E402  the renderers of every block
    autopilot_agreement, bench_mpc_line, bench_others, bench_physics, bench_planner_notes,
    bench_planner_table, bench_suites_table, bench_whatif, cli_attacks_summary, cli_attacks_table,
    console_attacks_table, console_pace, console_pace_table,
    dper_seeds, dper_sweep, followers_paired, followers_readme, learning_curves_dper, mission_docs,
    mission_readme, mission_scale, modes_ablation, modes_arbitration, modes_docs, modes_failures,
    modes_presets, modes_readme, pathplan_readme, scaleout, crosscheck_table)
from mission_tables import (  # noqa: E402
    initiative_ablations, initiative_sizes, initiative_sweep, mav_tasks, modes_operators, team_model_table,
    whatif_calibration)
from marl_tables import allocation_curves, allocation_readme, allocation_run_line  # noqa: E402


# ---------------------------------------------------------------------------- registry


@dataclass(frozen=True)
class Figure:
    """One command and the blocks it writes.

    Attributes:
        name: the figure's name (``docs/data/NAME.json``, ``<!-- figure: NAME/BLOCK -->``).
        command: its argv; ``{out}`` is a scratch directory, ``{python}`` this interpreter.
        result: the JSON the command writes, relative to ``{out}``.
        blocks: block name -> renderer of the stored data.
        plots: (file under ``{out}``, file under docs/figures/) to copy.
    """

    name: str
    command: list[str]
    result: str
    blocks: dict[str, Callable[[dict], str]]
    plots: list[tuple[str, str]] = field(default_factory=list)

REGISTRY: dict[str, Figure] = {}

def register(figure: Figure) -> Figure:
    REGISTRY[figure.name] = figure
    return figure

register(Figure("bench", ["{python}", "scripts/bench_all.py", "--out", "{out}/bench.json"], "bench.json",
                {"physics": bench_physics, "others": bench_others, "suites": bench_suites_table,
                 "planner": bench_planner_table, "planner-notes": bench_planner_notes, "mpc": bench_mpc_line,
                 "whatif": bench_whatif}))

register(Figure("mission", ["hut", "experiment", "mission", "--seeds", "2000-2049", "--out", "{out}"], "mission.json",
                {"readme": mission_readme, "docs": mission_docs}, [("mission.png", "mission_experiment.png")]))

register(Figure("mission-example", ["hut", "mission", "--seed", "0", "--out", "{out}", "--no-progress"],
                "mission.json", {}, [("map.png", "mission_map.png"), ("gantt.png", "mission_gantt.png")]))

register(Figure("modes", ["hut", "experiment", "modes", "--operators", "6", "--episodes", "6", "--evaluate",
                          "command", "--out", "{out}"],
                "modes.json", {"readme": modes_readme, "docs": modes_docs, "presets": modes_presets,
                               "arbitration": modes_arbitration, "failures": modes_failures,
                               "operators": modes_operators},
                [("modes.png", "modes.png"), ("modes_tracks.png", "modes_tracks.png")]))

register(Figure("mission-scale", ["hut", "bench", "mission", "--out", "{out}/mission_scale.json",
                                  "--plot", "{out}/mission_scale.png"], "mission_scale.json",
                {"readme": mission_scale}, [("mission_scale.png", "mission_scale.png")]))

register(Figure("modes-paper", ["{python}", "scripts/modes_paper.py", "{out}"], "modes_paper.json", {},
                [("modes_tracks_paper.png", "modes_tracks_paper.png")]))

register(Figure("modes-ablation", ["{python}", "scripts/modes_ablation.py", "{out}"], "modes/ablation.json",
                {"table": modes_ablation}))

register(Figure("followers", ["hut", "experiment", "followers", "--out", "{out}"], "followers.json",
                {"readme": followers_readme}, [("followers.png", "followers.png")]))

register(Figure("pathplan", ["hut", "experiment", "pathplan", "--out", "{out}"], "pathplan.json",
                {"readme": pathplan_readme}, [("pathplan.png", "pathplan.png")]))

register(Figure("learning-curves", ["hut", "experiment", "learning-curves", "--out", "{out}",
                                    "--runs-dir", "{out}/runs"], "learning_curves.json", {},
                [("learning_curves.png", "learning_curves.png")]))

register(Figure("learning-curves-dper", ["hut", "experiment", "learning-curves", "--algos", "cacer,cacer-dper,ddpg",
                                         "--seeds", "0-4", "--episodes", "800", "--out", "{out}",
                                         "--runs-dir", "runs"], "learning_curves.json",
                {"table": learning_curves_dper}, [("learning_curves.png", "learning_curves_dper.png")]))

register(Figure("dper-followers", ["hut", "compare", "followers", "--followers",
                                   "cacer,ddpg,runs/cacer-seed0/policy.pt,runs/ddpg-seed0/policy.pt,"
                                   "runs/cacer-dper-seed0/policy.pt", "--episodes", "60", "--seed", "1000",
                                   "--out", "{out}/followers.json", "--plot", "{out}/followers.png"],
                "followers.json", {"table": followers_paired}, [("followers.png", "dper_followers.png")]))

register(Figure("dper-sweep", ["{python}", "scripts/dper_sweep.py", "--out", "{out}", "--runs-dir", "{out}/runs"],
                "dper_sweep.json", {"table": dper_sweep}, [("dper_sweep.png", "dper_sweep.png")]))

register(Figure("dper-alpha", ["{python}", "scripts/dper_sweep.py", "--episodes", "800", "--seeds", "1-6",
                                "--only", "alpha0.3", "--curves-dir", "runs", "--out", "{out}", "--runs-dir",
                                "{out}/runs"],
                "dper_sweep.json", {"table": dper_seeds}, [("dper_sweep.png", "dper_alpha.png")]))

register(Figure("autopilot-agreement", ["{python}", "scripts/autopilot_agreement.py", "--json",
                                        "{out}/agreement.json"], "agreement.json",
                {"table": autopilot_agreement}))

register(Figure("scaleout", ["{python}", "scripts/scaleout_bench.py", "--json", "{out}/scaleout.json"],
                "scaleout.json", {"table": scaleout}))

register(Figure("console-pace", ["{python}", "scripts/console_pace.py", "--json", "{out}/console_pace.json"],
                "console_pace.json", {"readme": console_pace, "table": console_pace_table}))

register(Figure("cli-attacks", ["{python}", "scripts/cli_attacks.py", "--before", "c868abd", "--json",
                                "{out}/cli_attacks.json"], "cli_attacks.json",
                {"summary": cli_attacks_summary, "table": cli_attacks_table}))

register(Figure("console-attacks", ["{python}", "scripts/console_attacks.py", "--json", "{out}/console_attacks.json"],
                "console_attacks.json", {"table": console_attacks_table}))


# ---------------------------------------------------------------------------- running




register(Figure("whatif-calibration", ["{python}", "scripts/whatif_calibration.py", "--missions", "30", "--json",
                                       "{out}/calibration.json", "--plot", "{out}/calibration.png"], "calibration.json",
                {"table": whatif_calibration}, [("calibration.png", "whatif_calibration.png")]))
register(Figure("team-model", ["{python}", "scripts/team_model_table.py", "--json", "{out}/team_model.json"],
                "team_model.json", {"table": team_model_table}))
register(Figure("mav-tasks", ["{python}", "scripts/mav_tasks.py", "--json", "{out}/mav_tasks.json"],
                "mav_tasks.json", {"table": mav_tasks}))
register(Figure("initiative-ablations", ["{python}", "scripts/initiative.py", "--parts", "ablations", "--operators", "3",
                                         "--jobs", "2", "--out", "{out}", "--no-progress"],
                "initiative.json", {"table": initiative_ablations}, [("initiative.png", "initiative_ablations.png")]))
register(Figure("initiative-sweep", ["{python}", "scripts/initiative.py", "--parts", "sweep", "--sweep-operators", "4",
                                     "--sweep-episodes", "2", "--jobs", "2", "--out", "{out}", "--no-progress"],
                "initiative.json", {"table": initiative_sweep}, [("initiative.png", "initiative_sweep.png")]))
register(Figure("initiative-sizes", ["{python}", "scripts/initiative.py", "--parts", "sizes", "--sweep-operators", "4",
                                     "--sweep-episodes", "2", "--jobs", "2", "--out", "{out}", "--no-progress"],
                "initiative.json", {"table": initiative_sizes}, [("initiative.png", "initiative_sizes.png")]))
register(Figure("crosscheck", ["hut", "crosscheck", "jsbsim", "--out", "{out}/crosscheck.json",
                               "--plot", "{out}/crosscheck.png"], "crosscheck.json",
                {"table": crosscheck_table}, [("crosscheck.png", "crosscheck_jsbsim.png")]))
register(Figure("allocation-curves", ["{python}", "scripts/train_allocation.py", "--seeds", "0-2", "--out", "{out}",
                                      "--runs-dir", "runs"], "allocation_curves.json", {"table": allocation_curves},
                [("allocation_curves.png", "allocation_curves.png")]))
register(Figure("allocation", ["hut", "experiment", "allocation", "--seeds", "7000-7023", "--ray", "--num-cpus", "2", "--out",
                               "{out}"], "allocation.json",
                {"readme": allocation_readme, "docs": allocation_readme}, [("allocation.png", "allocation.png")]))
for _seed in (0, 2):  # the runs not shipped (scripts/train_allocation.py --ship best chose seed 1)
    register(Figure(f"allocation-seed{_seed}", ["hut", "experiment", "allocation", "--seeds", "7000-7023", "--allocator",
                                              f"runs/allocation-seed{_seed}/policy.pt", "--ray", "--num-cpus", "2",
                                              "--out", "{out}"], "allocation.json", {"line": allocation_run_line}))


def stored(name: str) -> dict | None:
    path = DATA / f"{name}.json"
    return json.loads(path.read_text()) if path.exists() else None


def blocks_in(text: str) -> list[re.Match]:
    return list(MARKER.finditer(text))


def render_document(text: str, path: Path, only: set[str] | None = None) -> str:
    """``text`` with every block (of the figures in ``only``, or all) rewritten from its data.

    Raises:
        KeyError: a block names a figure or a block that is not registered.
        FileNotFoundError: a figure's data has never been written.
    """
    def replace(match: re.Match) -> str:
        name, block = match["name"], match["block"]
        if only is not None and name not in only:
            return match.group(0)
        figure = REGISTRY.get(name)
        if figure is None or block not in figure.blocks:
            raise KeyError(f"{path.relative_to(ROOT)}: unknown block {name}/{block}; registered: "
                           + ", ".join(f"{f.name}/{b}" for f in REGISTRY.values() for b in f.blocks))
        data = stored(name)
        if data is None:
            raise FileNotFoundError(f"{path.relative_to(ROOT)}: no data for {name}; run "
                                    f"`python scripts/figures.py {name}`")
        return f"<!-- figure: {name}/{block} -->\n{figure.blocks[block](data)}<!-- /figure -->"

    return MARKER.sub(replace, text)


def render(only: set[str] | None = None, check: bool = False) -> list[str]:
    """Rewrite (or with ``check`` only compare) every document's blocks.

    Returns:
        The documents whose blocks differed from their data (before rewriting them).
    """
    differ = []
    for path in DOCUMENTS:
        text = path.read_text()
        new = render_document(text, path, only)
        if new != text:
            differ.append(str(path.relative_to(ROOT)))
            if not check:
                write_atomic(path, new)
    return differ


def store(figure: Figure, out: Path, wall_s: float, command: str) -> dict:
    """Keep the JSON ``figure``'s command wrote under ``out`` (with how it was made), copy its plots.

    Raises:
        RuntimeError: the JSON or a plot is missing.
    """
    import mujoco

    result_path = out / figure.result
    missing = [str(out / f) for f in [figure.result, *(src for src, _ in figure.plots)] if not (out / f).exists()]
    if missing:
        raise RuntimeError(f"{figure.name}: `{command}` wrote no {', '.join(missing)}")
    data = {"figure": figure.name, "command": command, "wall_s": round(wall_s, 1),
            "date": datetime.date.today().isoformat(), "commit": commit(),
            "machine": {"cpus": os.cpu_count(), "mujoco": mujoco.__version__},
            "result": json.loads(result_path.read_text())}
    write_json(DATA / f"{figure.name}.json", data)
    for source, target in figure.plots:
        write_atomic(FIGURES / target, (out / source).read_bytes())
    return data


def shown_command(figure: Figure, out: str = "OUT") -> str:
    return " ".join(a.format(out=out, python="python") for a in figure.command)


def run_figure(figure: Figure, extra: list[str] | None = None) -> dict:
    """Run ``figure``'s command (with ``extra`` arguments), then ``store`` what it wrote.

    Raises:
        RuntimeError: the command failed or wrote no JSON.
    """
    with tempfile.TemporaryDirectory() as out:
        argv = [a.format(out=out, python=sys.executable) for a in figure.command] + list(extra or [])
        shown = " ".join([shown_command(figure), *(extra or [])])
        print(f"{figure.name}: {shown}", file=sys.stderr, flush=True)
        start = time.perf_counter()
        done = subprocess.run(argv, cwd=ROOT)
        wall = time.perf_counter() - start
        if done.returncode != 0:
            raise RuntimeError(f"{figure.name}: `{shown}` failed (exit {done.returncode})")
        data = store(figure, Path(out), wall, shown)
    print(f"{figure.name}: {wall / 60:.1f} min", file=sys.stderr, flush=True)
    return data


def listing() -> str:
    lines = [f"{'figure':16} {'last took':>10}  {'blocks':40} command"]
    for figure in REGISTRY.values():
        data = stored(figure.name)
        took = "never run" if data is None else f"{data['wall_s'] / 60:.1f} min"
        where = sorted({f"{p.relative_to(ROOT)}" for p in DOCUMENTS
                        for m in blocks_in(p.read_text()) if m["name"] == figure.name})
        shown = shown_command(figure)
        lines.append(f"{figure.name:16} {took:>10}  {', '.join(where) or '-':40} {shown}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help=f"figures to run: {', '.join(REGISTRY)}")
    parser.add_argument("--all", action="store_true", help="run every figure")
    parser.add_argument("--skip-long", action="store_true",
                        help=f"with --all: skip figures whose last run took over {LONG_S / 60:.0f} min")
    parser.add_argument("--list", action="store_true", help="list the figures and exit")
    parser.add_argument("--render", action="store_true", help="rewrite every block from the stored JSON")
    parser.add_argument("--check", action="store_true", help="exit 1 if a block differs from its JSON")
    parser.add_argument("--from-dir", metavar="OUT", type=Path,
                        help="with one figure: take what its command wrote into OUT (you ran it there "
                             "yourself, as --list shows it) instead of running it")
    parser.add_argument("--took", type=float, metavar="SECONDS", help="with --from-dir: how long it ran")
    parser.add_argument("--bench-only", metavar="TARGETS",
                        help="with the bench figure: rerun only these benchmarks (comma-separated, e.g. planner) "
                             "and keep the others from docs/data/bench.json")
    args = parser.parse_args(argv)
    if args.bench_only is not None and (args.names != ["bench"] or stored("bench") is None):
        parser.error("--bench-only goes with the bench figure alone, once docs/data/bench.json exists")
    if args.from_dir is not None and (len(args.names) != 1 or args.took is None or args.took <= 0):
        parser.error("--from-dir takes exactly one figure name and --took SECONDS > 0")
    if args.from_dir is not None and not args.from_dir.is_dir():
        parser.error(f"--from-dir: {args.from_dir} is not a directory")
    unknown = [n for n in args.names if n not in REGISTRY]
    if unknown:
        parser.error(f"unknown figure(s) {', '.join(unknown)}; choose from {', '.join(REGISTRY)}")
    if args.list:
        print(listing())
        return 0
    try:
        if args.check:
            differ = render(check=True)
            for path in differ:
                print(f"{path}: blocks differ from docs/data; run `python scripts/figures.py --render`")
            return 1 if differ else 0
        names = list(REGISTRY) if args.all else args.names
        if args.all and args.skip_long:
            names = [n for n in names if (stored(n) or {}).get("wall_s", 0) <= LONG_S]
        if not names and not args.render:
            parser.error("name figures to run, or give --all, --render, --check or --list")
        for name in names:
            if args.from_dir is not None:
                store(REGISTRY[name], args.from_dir, args.took, shown_command(REGISTRY[name]))
            elif args.bench_only is not None:
                run_figure(REGISTRY[name], ["--only", args.bench_only, "--merge",
                                            str((DATA / "bench.json").relative_to(ROOT))])
            else:
                run_figure(REGISTRY[name])
        changed = render(set(names) if names and not args.render else None)
    except (KeyError, FileNotFoundError, RuntimeError) as error:
        print(f"error: {error.args[0] if isinstance(error, KeyError) else error}", file=sys.stderr)
        return 1
    for path in changed:
        print(f"rewrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
