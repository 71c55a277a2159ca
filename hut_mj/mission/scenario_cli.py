"""``hut scenario new | validate | show``: mission scenarios as files (``hut_mj.suite.scenario``).

``scenario_main`` takes the arguments after ``hut scenario`` and returns an exit status (0 done,
1 a scenario that cannot be flown, 2 a usage error), so ``hut_mj.cli`` can wire it in.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from hut_mj import arguments


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hut scenario", description="Mission scenarios as TOML files "
                                     "(docs/scenarios.md): write the seeded ones, check and show any.")
    sub = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    new = sub.add_parser("new", help="write the seeded scenario of mission/hut (or a tiled larger team) as a file")
    new.add_argument("--seed", type=arguments.seed, default=0, help="scenario seed (default 0)")
    new.add_argument("--packages", type=arguments.positive, default=1,
                     help="packages of the team side by side, 20 km apart (2: 10 aircraft, 4: 20; default 1)")
    new.add_argument("--formations", type=_formations, default=2,
                     help="formations beside the MAV, the enemy unchanged (1-8: 2 to 16 UAVs; default 2)")
    new.add_argument("--out", type=_toml_file, help="the file to write (default: print it)")
    validate = sub.add_parser("validate", help="check a scenario file; says what is wrong, where and the fix")
    validate.add_argument("file", help="FILE.toml, or a shipped scenario's name (paper)")
    show = sub.add_parser("show", help="describe a scenario (and plot its map)")
    show.add_argument("file", help="FILE.toml, or a shipped scenario's name (paper)")
    show.add_argument("--plot", type=_png_file, help="write its map as a PNG")
    return parser


def _formations(text: str) -> int:
    from hut_mj.suite.scenario import MAX_FORMATIONS

    value = arguments.count(text)
    if not 1 <= value <= MAX_FORMATIONS:
        raise argparse.ArgumentTypeError(f"must be from 1 to {MAX_FORMATIONS} (each a scout and an escort), got {value}")
    return value


def _checked(suffix: str):
    def parse(text: str) -> Path:
        from hut_mj.outputs import file_problem

        problem = file_problem(text, (suffix,))
        if problem is not None:
            raise argparse.ArgumentTypeError(problem)
        return Path(text)
    return parse


_toml_file, _png_file = _checked(".toml"), _checked(".png")


# ---------------------------------------------------------------------------------- the flags other commands share


def seed_of(args: argparse.Namespace) -> int:
    """``--seed``, or a ``--scenario``'s own dice seed, or 0."""
    if args.seed is not None:
        return args.seed
    return args.scenario.seed if getattr(args, "scenario", None) is not None else 0


def team_of_scenario(scenario) -> tuple[str, ...] | None:
    return None if scenario is None else scenario.names


def acmi_recorder(args: argparse.Namespace, title: str):
    """The Tacview recorder of ``--acmi FILE`` (None without), at the scenario's origin or
    ``--origin``."""
    if not getattr(args, "acmi", None):
        return None
    from hut_mj.viewer.acmi import AcmiRecorder, origin_of

    scenario = getattr(args, "scenario", None)
    origin = args.origin if getattr(args, "origin", None) is not None else origin_of(scenario)
    return AcmiRecorder(origin, title if scenario is None else f"{title}: {scenario.name}")


def scenario_file(text: str):
    """An argparse type: a scenario file (or a shipped one's name), read and checked at parse time."""
    from hut_mj.suite.scenario import ScenarioError, resolve

    try:
        return resolve(text)
    except (ScenarioError, FileNotFoundError, ValueError) as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def origin(text: str):
    from hut_mj.viewer.acmi import parse_origin

    try:
        return parse_origin(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def add_acmi_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--acmi", metavar="FILE.acmi", type=_checked(".acmi"),
                        help="also write the flight as a Tacview ACMI 2.1 file (docs/viewer.md)")
    parser.add_argument("--origin", type=origin, metavar="LAT,LON[,ALT]",
                        help="--acmi: the geodetic point of the map's origin (default the scenario's [origin], or 0,0)")




def world_of(args: argparse.Namespace):
    """The mission's seed (:func:`seed_of`) and the bounds of its world (``--scenario``'s, or the
    seeded scenario's): what every input is checked against before anything flies
    (``hut_mj.suite.bounds``)."""
    from hut_mj.suite.bounds import scenario_bounds

    seed = seed_of(args)
    scenario = getattr(args, "scenario", None)
    return seed, scenario_bounds(seed, args.random_events, None if scenario is None else {"scenario": scenario})


def events_of(args: argparse.Namespace, bounds=None) -> tuple:
    """The events of ``--events FILE`` (checked against the team, the scenario's or the default
    one, and the world's ``bounds``), none with ``--random-events``."""
    from hut_mj.suite.events import AIRCRAFT, load_events

    if args.events and args.random_events:
        raise ValueError("give --events FILE or --random-events, not both")
    team = team_of_scenario(getattr(args, "scenario", None)) or AIRCRAFT
    return load_events(args.events, bounds, aircraft=team) if args.events else ()


def add_scenario_flags(parser: argparse.ArgumentParser) -> None:
    """``--seed`` and ``--scenario`` of a command that flies one mission (``hut mission``, ``hut console``)."""
    parser.add_argument("--seed", type=arguments.seed, help="scenario seed (default 0; with --scenario: its dice, default "
                                                    "the file's seed)")
    parser.add_argument("--scenario", type=scenario_file, metavar="FILE.toml|paper",
                        help="fly a scenario file (docs/scenarios.md; paper: the paper's test scenario)")


def own_command(argv: Sequence[str]) -> int:
    """``hut scenario ...`` and ``hut bench mission ...``, which keep their own parsers."""
    if argv[:1] == ["scenario"]:
        return scenario_main(argv[1:])
    from hut_mj.mission.bench import bench_main

    return bench_main(argv[2:])


def describe(scenario) -> str:
    """A scenario in words: its world, its team, its air and its events."""
    from hut_mj.suite import threats

    s = scenario
    places = s.place_names
    lines = [f"scenario {s.name!r} (version {s.version}): {len(s.aircraft)} aircraft, {len(s.location)} task locations, "
             f"{sum(not t.decoy for t in s.target)} critical targets"
             + (f" and {sum(t.decoy for t in s.target)} decoys" if any(t.decoy for t in s.target) else "")
             + f", {len(s.sam)} SAM sites, {len(s.radar)} radar stations, {len(s.popup)} pop-ups, {len(s.event)} events; "
             f"time limit {s.time_limit:g} s; dice seed {s.seed}"]
    if s.description:
        lines.append(f"  {s.description}")
    lines.append(f"  origin {s.origin.latitude:g} N, {s.origin.longitude:g} E, {s.origin.altitude:g} m; map "
                 f"{s.map.describe()}; base ({s.base.x:.0f}, {s.base.y:.0f}) m")
    lines.append(f"  wind ({s.wind.east:g}, {s.wind.north:g}, {s.wind.up:g}) m/s; turbulence sigma "
                 f"{s.turbulence.sigma:g} m/s, length {s.turbulence.length:g} m")
    for k, place in enumerate(s.location):
        here = [f"CT{i + 1}" + (" (decoy)" if t.decoy else "") for i, t in enumerate(s.target) if t.location == places[k]]
        guard = [f"SAM{i + 1}" for i, m in enumerate(s.sam) if m.defends == places[k]]
        lines.append(f"  {places[k]} (A{k + 1}) at ({place.x:.0f}, {place.y:.0f}) m, "
                     f"{((place.x - s.base.x) ** 2 + (place.y - s.base.y) ** 2) ** 0.5 / 1000:.1f} km from the base"
                     + (f"; targets {', '.join(here)}" if here else "") + (f"; defended by {', '.join(guard)}" if guard else ""))
    for k, m in enumerate(s.sam):
        lines.append(f"  SAM{k + 1} at ({m.x:.0f}, {m.y:.0f}) m: radar {m.radar_range:.0f} m, kill "
                     f"{threats.SAM_KILL_FRACTION * m.radar_range:.0f} m")
    for k, r in enumerate(s.radar):
        lines.append(f"  radar{k + 1} at ({r.x:.0f}, {r.y:.0f}) m: range {r.range:.0f} m")
    for k, p in enumerate(s.popup):
        lines.append(f"  pop-up SAM {k + 1} at {p.time:g} s at ({p.x:.0f}, {p.y:.0f}) m: radar {p.radar_range:.0f} m")
    loadout = s.loadout()
    for a, missiles in zip(s.aircraft, loadout):
        lines.append(f"  {a.name}: {a.airframe}" + (f" in {a.formation}" if a.formation else "")
                     + f", {missiles} missiles, starts at ({a.x:.0f}, {a.y:.0f}) m, {a.altitude:.0f} m, {s.start_speed(a):g} m/s")
    for e in s.event:
        lines.append(f"  event {e.kind} of {e.aircraft} at {e.time:g} s")
    return "\n".join(lines)


def plot(scenario, path: Path) -> Path:
    """The scenario's map (PNG, atomically): threat field, SAM kill zones (pop-ups dashed), radars,
    task locations, targets (decoys gray), the base and the team's start."""
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np
    from matplotlib import pyplot

    from hut_mj import situation
    from hut_mj.outputs import save_figure
    from hut_mj.suite import threats
    from planner.render import agent_colours

    s = scenario
    xy = [(m.x, m.y, m.radar_range, True) for m in s.sam] + [(r.x, r.y, r.range, False) for r in s.radar]
    units = situation.Units(np.array([[x, y] for x, y, _, _ in xy]).reshape(-1, 2), np.array([r for *_, r, _ in xy]),
                            np.array([threats.SAM_KILL_FRACTION * r if sam else 0.0 for *_, r, sam in xy]),
                            np.array([threats.SAM_NO_ESCAPE_FRACTION * r if sam else 0.0 for *_, r, sam in xy]))
    points = np.array([[p.x, p.y] for p in s.location] + [[a.x, a.y] for a in s.aircraft] + [[s.base.x, s.base.y]]
                      + [[x, y] for x, y, _, _ in xy] + [[p.x, p.y] for p in s.popup])
    lo, hi = points.min(axis=0) - 1500.0, points.max(axis=0) + 1500.0
    side = float(max(hi - lo))
    frame = situation.MapFrame(tuple((lo + hi) / 2), side, 240)
    figure, axes = pyplot.subplots(figsize=(8, 8), dpi=110)
    try:
        extent = (frame.centre[0] - side / 2, frame.centre[0] + side / 2, frame.centre[1] - side / 2,
                  frame.centre[1] + side / 2)
        axes.imshow(situation.threat_image(units, frame) / 255.0, extent=extent, origin="upper", cmap="Reds",
                    vmin=0, vmax=1, alpha=0.75)
        for k, m in enumerate(s.sam):
            axes.add_patch(pyplot.Circle((m.x, m.y), threats.SAM_KILL_FRACTION * m.radar_range, fill=False,
                                         color="darkred", lw=1.0))
            axes.plot(m.x, m.y, marker="^", color="darkred", ms=7)
            axes.annotate(f"SAM{k + 1}", (m.x, m.y), textcoords="offset points", xytext=(6, -12), fontsize=7)
        for p in s.popup:
            axes.add_patch(pyplot.Circle((p.x, p.y), threats.SAM_KILL_FRACTION * p.radar_range, fill=False,
                                         color="darkred", lw=1.0, ls="--"))
            axes.annotate(f"pop-up {p.time:g} s", (p.x, p.y), textcoords="offset points", xytext=(6, 6), fontsize=7)
        for r in s.radar:
            axes.plot(r.x, r.y, marker="s", color="orange", ms=5)
        for k, p in enumerate(s.location):
            axes.plot(p.x, p.y, marker="o", mfc="none", mec="black", ms=12)
            axes.annotate(f"TL{k + 1}", (p.x, p.y), textcoords="offset points", xytext=(8, 8), fontsize=9)
        for k, t in enumerate(s.target):
            x, y = s.target_xy(k)
            axes.plot(x, y, marker="D", color="gray" if t.decoy else "black", ms=8)
            axes.annotate(f"CT{k + 1}" + (" (decoy)" if t.decoy else ""), (x, y), textcoords="offset points",
                          xytext=(8, -14), fontsize=8)
        axes.plot(s.base.x, s.base.y, marker="*", color="black", ms=14)
        colours = agent_colours(list(s.names))
        for a in s.aircraft:
            axes.plot(a.x, a.y, marker="o", color=colours[a.name], ms=5, label=a.name)
        axes.set_xlim(extent[0], extent[1])
        axes.set_ylim(extent[2], extent[3])
        axes.set_aspect("equal")
        axes.set_xlabel("east (m)")
        axes.set_ylabel("north (m)")
        axes.set_title(f"scenario {s.name!r}: {len(s.aircraft)} aircraft", fontsize=10)
        if len(s.aircraft) <= 10:
            axes.legend(fontsize=7, loc="lower left")
        figure.tight_layout()
        save_figure(figure, path)
    finally:
        pyplot.close(figure)
    return Path(path)


def scenario_main(argv: Sequence[str]) -> int:
    """``hut scenario new|validate|show ...``.

    Returns:
        Exit status: 0 done, 1 a scenario that cannot be flown (the message says where and the
        fix), 2 a usage error.
    """
    try:
        args = _parser().parse_args(list(argv))
    except SystemExit as exit_:
        return int(exit_.code or 0)
    from hut_mj.suite.scenario import ScenarioError, generate, resolve, scenario_text, tile, write_scenario

    try:
        if args.action == "new":
            scenario = generate(args.seed, formations=args.formations)
            if args.packages > 1:
                scenario = tile(scenario, args.packages)
            if args.out is None:
                sys.stdout.write(scenario_text(scenario))
            else:
                write_scenario(scenario, args.out)
                print(f"wrote {args.out}: {len(scenario.aircraft)} aircraft, {len(scenario.location)} task locations "
                      f"(hut mission --scenario {args.out})")
            return 0
        scenario = resolve(args.file)
    except (ScenarioError, FileNotFoundError, ValueError) as error:
        print(f"hut scenario: {error}", file=sys.stderr)
        return 1
    if args.action == "validate":
        print(f"{args.file}: a valid scenario (version {scenario.version}): {len(scenario.aircraft)} aircraft, "
              f"{len(scenario.location)} task locations, {len(scenario.target)} targets")
        return 0
    print(describe(scenario))
    if args.plot is not None:
        plot(scenario, args.plot)
        print(f"map written to {args.plot}")
    return 0
