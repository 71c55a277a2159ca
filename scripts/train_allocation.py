"""Train the weapon allocation (skrl MAPPO on the allocation environment), seed by seed, and draw
the learning curves over the seeds.

    python scripts/train_allocation.py --seeds 0-2 --out OUT          # runs/allocation-seed{0,1,2}
    python scripts/train_allocation.py --seeds 0-2 --out OUT --ray    # the seeds as Ray tasks
    python scripts/train_allocation.py --ship runs/allocation-seed1   # its policy -> rl/checkpoints
    python scripts/train_allocation.py --seeds 0-2 --ship best        # the best run of the seeds

A run directory that holds a finished run (``curve.json`` and ``policy.pt`` of the same
configuration) is reused, not retrained (``--force`` retrains). OUT gets
``allocation_curves.json`` (every run's missions and curves) and ``allocation_curves.png``.
The shipped ``rl/checkpoints/allocation.pt`` is ``--ship best`` of seeds 0-2: the last networks
of the run with the highest mean allocation reward over its last ``WINDOW`` training missions
(chosen on training scenarios only, never on the held-out ones of ``hut experiment allocation``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT)]

from hut_mj.cli import seed_list  # noqa: E402
from hut_mj.mission import allocation_train as training  # noqa: E402
from hut_mj.outputs import save_figure, write_atomic, write_json  # noqa: E402

SHIPPED = ROOT / "rl" / "checkpoints" / "allocation.pt"
#: Running means of the curves, missions.
WINDOW = 40


def run_dir(runs: Path, seed: int) -> Path:
    return runs / f"allocation-seed{seed}"


def finished(path: Path, config: dict) -> dict | None:
    """The run in ``path`` when it is finished and was made with ``config``."""
    curve = path / "curve.json"
    if not (curve.is_file() and (path / "policy.pt").is_file()):
        return None
    data = json.loads(curve.read_text())
    return data if data.get("config") == config else None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=seed_list, default=[0, 1, 2], help="run seeds (default 0-2)")
    parser.add_argument("--steps", type=int, help="environment steps per run (default: the config's)")
    parser.add_argument("--num-envs", type=int, help="missions side by side (default: the config's)")
    parser.add_argument("--runs-dir", type=Path, default=ROOT / "runs", help="where the runs live (default runs/)")
    parser.add_argument("--out", type=Path, help="write allocation_curves.json and .png here")
    parser.add_argument("--force", action="store_true", help="retrain runs that are there already")
    parser.add_argument("--ray", action="store_true", help="train the seeds as Ray tasks (pip install -e '.[ray]')")
    parser.add_argument("--num-cpus", type=int, help="cores of the local Ray (default: all)")
    parser.add_argument("--ship", metavar="RUN_DIR|best",
                        help="copy RUN_DIR/policy.pt to rl/checkpoints/allocation.pt (and do nothing else); 'best': "
                             f"the finished run of --seeds in --runs-dir with the highest mean reward over its last "
                             f"{WINDOW} training missions")
    args = parser.parse_args(argv)
    if args.ship is not None:
        if args.ship == "best":
            scores = {}
            for seed in args.seeds:
                data = finished(run_dir(args.runs_dir, seed), training.config_dict(
                    training.AllocationTrainConfig(seed=seed, **_overrides(args))))
                if data is None:
                    parser.error(f"--ship best: run seed {seed} is not finished in {args.runs_dir} with this "
                                 "configuration (train it first, with the same --steps and --num-envs)")
                scores[seed] = summarize({seed: data})["runs"][str(seed)]["last"]["return"]
            best = max(scores, key=lambda seed: (scores[seed], -seed))
            print("last-" + str(WINDOW) + " reward: " + ", ".join(f"seed {s} {v:.1f}" for s, v in scores.items())
                  + f"; shipping seed {best}")
            ship = run_dir(args.runs_dir, best)
        else:
            ship = Path(args.ship)
        source = ship / "policy.pt"
        if not source.is_file():
            parser.error(f"--ship {args.ship}: no policy.pt there (train the run first)")
        from hut_mj.mission.allocation_policy import load_policy

        load_policy(source)  # an allocation policy, or a clear error
        write_atomic(SHIPPED, source.read_bytes())
        print(f"shipped {source} -> {SHIPPED}")
        return 0
    configs = {seed: training.config_dict(training.AllocationTrainConfig(seed=seed, **_overrides(args)))
               for seed in args.seeds}
    runs: dict[int, dict] = {}
    todo = []
    for seed, config in configs.items():
        done = None if args.force else finished(run_dir(args.runs_dir, seed), config)
        if done is not None:
            print(f"seed {seed}: reusing {run_dir(args.runs_dir, seed)}", file=sys.stderr)
            runs[seed] = done
        else:
            todo.append(seed)
    if todo:
        from hut_mj.scaleout import RayOptions, Unit, run_units

        units = [Unit(f"seed {seed}", training.train_unit,
                      dict(config=configs[seed], run_dir=str(run_dir(args.runs_dir, seed)), progress=not args.ray))
                 for seed in todo]
        ray = RayOptions(num_cpus=args.num_cpus) if args.ray else None
        results = run_units(units, ray, desc="train allocation")
        for seed in todo:
            runs[seed] = results[f"seed {seed}"]
    figures = summarize(runs)
    for seed in sorted(runs):
        last = figures["runs"][str(seed)]["last"]
        print(f"seed {seed}: {len(runs[seed]['missions'])} missions in {runs[seed]['wall_seconds'] / 60:.0f} min; last "
              f"{WINDOW}: return {last['return']:.1f}, success {last['success']:.2f}, suppress {last['suppress']:.2f}")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        write_json(args.out / "allocation_curves.json", figures)
        plot(figures, args.out / "allocation_curves.png")
        print(f"curves written to {args.out}/")
    return 0


def _overrides(args) -> dict:
    return {k: v for k, v in (("steps", args.steps), ("num_envs", args.num_envs)) if v is not None}


def summarize(runs: dict[int, dict]) -> dict:
    """Every run's curve, its first and last ``WINDOW`` missions, and the mean over the seeds."""
    import numpy as np

    out = {"window": WINDOW, "runs": {}}
    for seed, run in sorted(runs.items()):
        missions = run["missions"]
        curve = training.curve(missions, WINDOW)

        def part(ms):
            allocations = [a for m in ms for a in m["allocations"]]
            return {"missions": len(ms), "return": float(np.mean([m["return"] for m in ms])),
                    "success": float(np.mean([m["success"] for m in ms])),
                    "missiles": float(np.mean([m["missiles_fired"] for m in ms])),
                    "suppress": float(np.mean([a["choice"][0] == "suppress" for a in allocations]))
                    if allocations else float("nan")}

        out["runs"][str(seed)] = {"config": run["config"], "wall_seconds": run["wall_seconds"],
                                  "curve": curve, "first": part(missions[:WINDOW]), "last": part(missions[-WINDOW:]),
                                  "missions": [{k: m[k] for k in ("scenario", "success", "return", "missiles_fired",
                                                                  "mission_time", "decisions")}
                                               | {"suppress": [a["choice"][0] == "suppress" for a in m["allocations"]]}
                                               for m in missions]}
    return out


def plot(figures: dict, path: Path) -> Path:
    """Return, success and the share of suppressions along training, every seed."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot

    figure, axes = pyplot.subplots(1, 3, figsize=(15, 4.2), dpi=110)
    try:
        for seed, run in figures["runs"].items():
            curve = run["curve"]
            for ax, key in zip(axes, ("return", "success", "suppress")):
                ax.plot(curve["missions"], curve[key], label=f"seed {seed}")
        for ax, label in zip(axes, ("allocation reward per mission", "success rate", "decisions that suppress")):
            ax.set_xlabel("training missions")
            ax.set_ylabel(f"{label} (running mean of {figures['window']})")
            ax.legend(fontsize=8)
        figure.suptitle("weapon allocation, skrl MAPPO: learning curves (training scenarios, random events on)")
        figure.tight_layout()
        save_figure(figure, path)
    finally:
        pyplot.close(figure)
    return path


if __name__ == "__main__":
    sys.exit(main())
