"""Which of the human's mechanisms does what, and where mixed initiative overtakes autonomy.

Two parts, both about the mode experiment of ``hut experiment modes`` (docs/mission.md):

* **ablations**: the experiment's held-out missions (read back from ``docs/data/modes.json``:
  its operators, episodes, seeds and configuration) flown again in mixed mode with one
  mechanism off at a time, each paired with the experiment's own mixed and autonomous missions:
  no extra information (the pilot's feed off: ``--feed 0``), no reallocation, no evaluation (the
  team projects nothing), no trust dynamics (trust stays where it starts), no practice;
* **sweep**: on scenarios of their own (seeds from 5000, never used to shape anything), mixed
  against autonomous, paired, over the pilot's information quality (feed coverage 0, 0.4, 0.8)
  x the rate of the team's picture errors (error scale 0.5, 1, 2), and over the veto window
  (2, 5, 10, 20 s) at the defaults;
* **sizes**: on the same scenarios, mixed against autonomous, paired, with one MAV and 1, 2 or 4
  formations (2, 4, 8 UAVs: ``hut scenario new --formations F``, the seeded enemy, so the team
  flies on its picture), the team model's defaults otherwise.

Usage::

    python scripts/initiative.py --out OUT [--parts ablations,sweep,sizes] [--operators 15]
        [--sweep-operators 6 --sweep-episodes 3] [--jobs 2]

Writes ``OUT/initiative.json`` (every cell's figures and paired differences with standard
errors) and ``OUT/initiative.png``. ``--operators K`` flies the ablations on the experiment's
first K operators (all their episodes); the sweep's and the sizes' cells fly
``--sweep-operators`` x ``--sweep-episodes`` missions each.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT)]

from hut_mj.evaluation.stats import paired_stats  # noqa: E402
from hut_mj.mission.executor import MissionConfig  # noqa: E402
from hut_mj.mission.modes import crew, design, fly_modes  # noqa: E402
from hut_mj.mission.operators import Mechanisms  # noqa: E402
from hut_mj.mission.picture import PictureConfig  # noqa: E402
from hut_mj.mission.whatif import ProjectionConfig  # noqa: E402
from hut_mj.mission.run import fly_batch  # noqa: E402
from hut_mj.outputs import save_figure, write_json  # noqa: E402
from hut_mj.suite.scenario import generate  # noqa: E402

#: The sweep's scenarios start here (held out: nothing was shaped on them).
SWEEP_SEED = 5000
COVERAGES = (0.0, 0.4, 0.8)
ERROR_SCALES = (0.5, 1.0, 2.0)
VETO_WINDOWS = (2.0, 5.0, 10.0, 20.0)
#: The team sizes: formations beside the one MAV (2 is the seeded team; 1, 2, 4 formations are
#: 2, 4, 8 UAVs, Parasuraman et al.'s 4 and 8 robots among them).
FORMATIONS = (1, 2, 4)
PARTS = ("ablations", "sweep", "sizes")
#: Each ablation: (label, what changes in the configuration, the operators' mechanisms).
ABLATIONS: dict[str, tuple[str, Any, Mechanisms]] = {
    "information": ("no extra information (no feed)", lambda c: replace(c, picture=replace(c.picture, coverage=0.0)),
                    Mechanisms()),
    "reallocation": ("no reallocation", lambda c: c, Mechanisms(reallocate=False)),
    "evaluation": ("no evaluation", lambda c: replace(c, evaluate=()), Mechanisms()),
    "trust": ("no trust dynamics", lambda c: c, Mechanisms(trust=False)),
    "practice": ("no practice", lambda c: c, Mechanisms(practice=False)),
}


def _row(result) -> dict[str, Any]:
    return {"seed": result.seed, "success": bool(result.success), "mission_time": float(result.mission_time),
            "missiles_fired": int(result.missiles_fired), "lost": list(result.lost), "end": result.end}


def _cell(missions: list[dict], against: dict[str, list[dict]]) -> dict[str, Any]:
    """A cell's figures and its paired differences with each of ``against``."""
    success = np.array([m["success"] for m in missions], float)
    times = [m["mission_time"] for m in missions if m["success"]]
    out: dict[str, Any] = {"missions": len(missions), "successes": int(success.sum()),
                           "time_successful": float(np.mean(times)) if times else None,
                           "missiles": float(np.mean([m["missiles_fired"] for m in missions])),
                           "mav_lost": int(sum("MAV" in m["lost"] for m in missions)),
                           "uavs_lost": float(np.mean([len([a for a in m["lost"] if a != "MAV"]) for m in missions]))}
    for name, other in against.items():
        assert [m["seed"] for m in other] == [m["seed"] for m in missions], f"{name} is not paired"
        out[f"success - {name}"] = paired_stats([float(a["success"]) - float(b["success"])
                                                 for a, b in zip(missions, other)])
        out[f"time - {name} (both successful)"] = paired_stats(
            [a["mission_time"] - b["mission_time"] for a, b in zip(missions, other) if a["success"] and b["success"]])
    return out


def _config(stored: dict) -> MissionConfig:
    """The experiment's configuration, as ``modes.json`` records it."""
    picture = stored["picture"]
    return MissionConfig(router=stored["router"], follower=stored["follower"], veto_window=stored["veto_window"],
                         evaluate=tuple(stored["evaluate"]), projection=ProjectionConfig(),
                         picture=PictureConfig(enabled=picture["enabled"], error_scale=picture["error_scale"],
                                               coverage=picture["coverage"]))


def _fly(job: tuple) -> dict[str, list[dict]]:
    """One batch of missions (a job of the pool): ``fly_modes``'s rows per mode; with a number
    of formations, each mission on its own seed's scenario with that team (one copy each: a
    batch flies one world)."""
    operators, episodes, seed, config, modes, mechanisms, formations, progress = job
    if formations is None:
        results, _, _, _ = fly_modes(operators, episodes, seed, config, True, progress, modes, mechanisms)
        return {mode: [_row(r) for r in results[mode]] for mode in modes}
    people, pairs, seeds = design(operators, episodes, seed)
    out: dict[str, list[dict]] = {}
    for mode in modes:
        team = crew(people, pairs, seed, mechanisms)
        out[mode] = [_row(fly_batch([s], config, random_events=True, progress=progress, operators=[person],
                                    modes=[mode], scenario=generate(s, formations=formations))[0])
                     for s, person in zip(seeds, team)]
    return out


def _run(jobs: dict[str, tuple], workers: int) -> dict[str, dict[str, list[dict]]]:
    """Every job's rows, flown in ``workers`` processes (1: here, one after the other); the
    same rows either way, since every mission is seeded."""
    if workers <= 1:
        return {name: _fly(job) for name, job in jobs.items()}
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {name: pool.submit(_fly, job[:-1] + (False,)) for name, job in jobs.items()}
        out = {}
        for name, future in futures.items():
            out[name] = future.result()
            print(f"flown: {name}", file=sys.stderr, flush=True)
        return out


def ablation_jobs(operators: int | None, progress: bool) -> tuple[dict[str, tuple], dict[str, Any]]:
    """The ablations' batches, and what assembling them needs (the experiment's own missions)."""
    path = ROOT / "docs" / "data" / "modes.json"
    if not path.exists():
        sys.exit(f"{path} is missing; run `python scripts/figures.py modes` first")
    stored = json.loads(path.read_text())["result"]
    everyone, episodes = len(stored["operators"]), stored["episodes"]
    k = everyone if operators is None else min(operators, everyone)
    seed = stored["scenario_seeds"][0]
    config = _config(stored)
    base = {mode: stored["per_mission"][mode][: k * episodes] for mode in ("mixed", "autonomous")}
    jobs = {f"ablation {name}": (k, episodes, seed, change(config), ("mixed",), mechanisms, None, progress)
            for name, (label, change, mechanisms) in ABLATIONS.items()}
    return jobs, {"operators": k, "episodes": episodes, "seed": seed, "base": base}


def ablations(rows: dict[str, dict[str, list[dict]]], context: dict[str, Any]) -> dict[str, Any]:
    """The ablations' cells, each paired with the experiment's mixed and autonomous missions."""
    base = context["base"]
    cells = {"mixed (the experiment)": _cell(base["mixed"], {"autonomous": base["autonomous"]})}
    for name, (label, _, _) in ABLATIONS.items():
        cells[label] = _cell(rows[f"ablation {name}"]["mixed"], {"mixed": base["mixed"], "autonomous": base["autonomous"]})
        print(f"ablation {label}: {cells[label]['successes']}/{cells[label]['missions']}", file=sys.stderr, flush=True)
    return {"operators": context["operators"], "episodes": context["episodes"], "seed": context["seed"], "cells": cells}


def sweep_jobs(operators: int, episodes: int, progress: bool) -> dict[str, tuple]:
    """The sweep's batches: autonomous per error scale, mixed per (coverage, error scale) and per
    veto window."""
    config = MissionConfig(evaluate=("command",))
    jobs = {}
    for scale in ERROR_SCALES:
        picture = PictureConfig(error_scale=scale)
        jobs[f"sweep autonomous {scale:g}"] = (operators, episodes, SWEEP_SEED, replace(config, picture=picture),
                                               ("autonomous",), Mechanisms(), None, progress)
        for coverage in COVERAGES:
            jobs[f"sweep mixed {coverage:g} {scale:g}"] = (
                operators, episodes, SWEEP_SEED, replace(config, picture=replace(picture, coverage=coverage)),
                ("mixed",), Mechanisms(), None, progress)
    for window in VETO_WINDOWS:
        jobs[f"sweep window {window:g}"] = (operators, episodes, SWEEP_SEED, replace(config, veto_window=window),
                                            ("mixed",), Mechanisms(), None, progress)
    return jobs


def sweep(rows: dict[str, dict[str, list[dict]]], operators: int, episodes: int) -> dict[str, Any]:
    """The sweep's cells, each paired with autonomy on the same scenarios and picture errors."""
    autonomous = {scale: rows[f"sweep autonomous {scale:g}"]["autonomous"] for scale in ERROR_SCALES}
    grid, windows = [], []
    for scale in ERROR_SCALES:
        for coverage in COVERAGES:
            cell = _cell(rows[f"sweep mixed {coverage:g} {scale:g}"]["mixed"], {"autonomous": autonomous[scale]})
            grid.append({"coverage": coverage, "error_scale": scale, **cell})
            print(f"sweep coverage {coverage:g} x errors {scale:g}: mixed {cell['successes']}/{cell['missions']}, "
                  f"success - autonomous {cell['success - autonomous']['mean']:+.2f}", file=sys.stderr, flush=True)
    for window in VETO_WINDOWS:
        windows.append({"veto_window": window,
                        **_cell(rows[f"sweep window {window:g}"]["mixed"], {"autonomous": autonomous[1.0]})})
    return {"operators": operators, "episodes": episodes, "seed": SWEEP_SEED,
            "autonomous": {str(s): _cell(r, {}) for s, r in autonomous.items()},
            "grid": grid, "veto_windows": windows}


def size_jobs(operators: int, episodes: int, progress: bool) -> dict[str, tuple]:
    """The team sizes' batches: autonomous and mixed per number of formations."""
    config = MissionConfig(evaluate=("command",))
    return {f"size {mode} {formations}": (operators, episodes, SWEEP_SEED, config, (mode,), Mechanisms(), formations,
                                          progress)
            for formations in FORMATIONS for mode in ("autonomous", "mixed")}


def sizes(rows: dict[str, dict[str, list[dict]]], operators: int, episodes: int) -> dict[str, Any]:
    """The team sizes' cells: mixed paired with autonomy on the same scenarios and team."""
    cells = []
    for formations in FORMATIONS:
        autonomous = rows[f"size autonomous {formations}"]["autonomous"]
        cell = _cell(rows[f"size mixed {formations}"]["mixed"], {"autonomous": autonomous})
        cells.append({"formations": formations, "uavs": 2 * formations, "autonomous": _cell(autonomous, {}), **cell})
        print(f"sizes {2 * formations} UAVs: mixed {cell['successes']}/{cell['missions']}, autonomous "
              f"{cells[-1]['autonomous']['successes']}/{cell['missions']}, success - autonomous "
              f"{cell['success - autonomous']['mean']:+.2f}", file=sys.stderr, flush=True)
    return {"operators": operators, "episodes": episodes, "seed": SWEEP_SEED, "cells": cells}


def plot(result: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot

    panels = [p for p in PARTS if p in result]
    count = len(panels) + ("sweep" in result)
    figure, axes = pyplot.subplots(1, count, figsize=(6 * count, 4.8), dpi=100, squeeze=False)
    axes = list(axes[0])
    try:
        if "ablations" in result:
            ax = axes.pop(0)
            cells = result["ablations"]["cells"]
            labels = list(cells)
            means = [cells[k]["success - autonomous"]["mean"] for k in labels]
            ses = [cells[k]["success - autonomous"]["se"] for k in labels]
            ax.barh(range(len(labels)), means, xerr=ses, color="#2f855a")
            ax.axvline(0.0, color="black", lw=0.8)
            ax.set_yticks(range(len(labels)), labels, fontsize=8)
            ax.invert_yaxis()
            ax.set_xlabel("success, mixed variant - autonomous (paired, +- SE)")
            ax.set_title("ablations: one mechanism off at a time", fontsize=10)
        if "sweep" in result:
            s = result["sweep"]
            ax = axes.pop(0)
            grid = np.full((len(ERROR_SCALES), len(COVERAGES)), np.nan)
            for cell in s["grid"]:
                grid[ERROR_SCALES.index(cell["error_scale"]), COVERAGES.index(cell["coverage"])] = \
                    cell["success - autonomous"]["mean"]
            image = ax.imshow(grid, cmap="RdBu", vmin=-0.5, vmax=0.5, origin="lower")
            for cell in s["grid"]:
                d = cell["success - autonomous"]
                ax.text(COVERAGES.index(cell["coverage"]), ERROR_SCALES.index(cell["error_scale"]),
                        f"{d['mean']:+.2f}\n+-{d['se']:.2f}", ha="center", va="center", fontsize=8)
            ax.set_xticks(range(len(COVERAGES)), [f"{c:g}" for c in COVERAGES])
            ax.set_yticks(range(len(ERROR_SCALES)), [f"{e:g}" for e in ERROR_SCALES])
            ax.set_xlabel("the pilot's feed: coverage (information quality)")
            ax.set_ylabel("the team's picture errors: scale")
            ax.set_title("success, mixed - autonomous (paired)", fontsize=10)
            figure.colorbar(image, ax=ax, fraction=0.046)
            ax = axes.pop(0)
            windows = s["veto_windows"]
            ax.errorbar([w["veto_window"] for w in windows], [w["success - autonomous"]["mean"] for w in windows],
                        yerr=[w["success - autonomous"]["se"] for w in windows], marker="o", color="#2f855a")
            ax.axhline(0.0, color="black", lw=0.8)
            ax.set_xlabel("veto window (s)")
            ax.set_ylabel("success, mixed - autonomous (paired, +- SE)")
            ax.set_title("the veto window", fontsize=10)
        if "sizes" in result:
            ax = axes.pop(0)
            cells = result["sizes"]["cells"]
            uavs = [c["uavs"] for c in cells]
            ax.errorbar(uavs, [c["success - autonomous"]["mean"] for c in cells],
                        yerr=[c["success - autonomous"]["se"] for c in cells], marker="o", color="#2f855a",
                        label="mixed - autonomous (paired, +- SE)")
            ax.plot(uavs, [c["successes"] / c["missions"] for c in cells], "s--", color="#2b6cb0", label="mixed success")
            ax.plot(uavs, [c["autonomous"]["successes"] / c["missions"] for c in cells], "^--", color="#718096",
                    label="autonomous success")
            ax.axhline(0.0, color="black", lw=0.8)
            ax.set_xticks(uavs)
            ax.set_xlabel("UAVs beside the one MAV")
            ax.set_ylabel("success (rate, or difference)")
            ax.set_title("the team's size", fontsize=10)
            ax.legend(fontsize=8)
        figure.tight_layout()
        save_figure(figure, path)
    finally:
        pyplot.close(figure)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, type=Path, help="output directory")
    parser.add_argument("--parts", default="ablations,sweep,sizes", help="ablations, sweep, sizes (comma-separated)")
    parser.add_argument("--operators", type=int, default=None,
                        help="ablations: the experiment's first K operators (default: all)")
    parser.add_argument("--sweep-operators", type=int, default=6, help="sweep and sizes: operators (default 6)")
    parser.add_argument("--sweep-episodes", type=int, default=3, help="sweep and sizes: episodes each (default 3)")
    parser.add_argument("--jobs", type=int, default=1,
                        help="batches of missions flown at once, one process each (default 1; the same figures)")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    parts = [p.strip() for p in args.parts.split(",") if p.strip()]
    bad = [p for p in parts if p not in PARTS]
    if bad or not parts:
        parser.error(f"--parts: unknown {', '.join(bad) or 'nothing given'}; choose from {', '.join(PARTS)}")
    for name, value in (("--operators", args.operators), ("--sweep-operators", args.sweep_operators),
                        ("--sweep-episodes", args.sweep_episodes), ("--jobs", args.jobs)):
        if value is not None and value < 1:
            parser.error(f"{name} must be >= 1, got {value}")
    args.out.mkdir(parents=True, exist_ok=True)
    progress = not args.no_progress
    jobs: dict[str, tuple] = {}
    if "ablations" in parts:
        ablation, context = ablation_jobs(args.operators, progress)
        jobs.update(ablation)
    if "sweep" in parts:
        jobs.update(sweep_jobs(args.sweep_operators, args.sweep_episodes, progress))
    if "sizes" in parts:
        jobs.update(size_jobs(args.sweep_operators, args.sweep_episodes, progress))
    rows = _run(jobs, args.jobs)
    result: dict[str, Any] = {}
    if "ablations" in parts:
        result["ablations"] = ablations(rows, context)
    if "sweep" in parts:
        result["sweep"] = sweep(rows, args.sweep_operators, args.sweep_episodes)
    if "sizes" in parts:
        result["sizes"] = sizes(rows, args.sweep_operators, args.sweep_episodes)
    write_json(args.out / "initiative.json", result)
    plot(result, args.out / "initiative.png")
    print(f"written {args.out / 'initiative.json'} and initiative.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
