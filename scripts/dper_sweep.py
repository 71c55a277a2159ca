"""A light sweep of CACER-DPER's [design] replay knobs (``rl.flocking.DPERConfig``): short runs
of one seed, each paired with the defaults' run of the same length on the same training
scenarios (episodes end only at the time limit, so one seed flies the same scenarios in the
same order whatever the learner does; beta anneals over the run's length, so the defaults are
retrained at that length too).

Variants, one knob at a time from the defaults (alpha 0.6, beta0 0.4, memories of 50,000 and
25,000): the priority exponent, which shapes both memories' sampling, at ``alpha0.3`` (nearer
uniform) and ``alpha1.0`` (fully proportional); ``beta1.0``, the full importance-sampling
correction from the start; ``small``, memories of 20,000 (critic) and 5,000 (actor), small
enough to wrap within a short run (the defaults' fill at about 420 and 700 episodes).

Usage: python scripts/dper_sweep.py [--episodes 400] [--seed 0] [--only NAME,...]
       [--runs-dir runs/dper-sweep] [--out out/dper-sweep] [--threads 1]
Trains the variants missing in RUNS_DIR (``--only``: just those, e.g. to train two sets side
by side), reuses finished ones, and when every variant is there prints a table and writes
OUT/dper_sweep.json and OUT/dper_sweep.png. About 8 min per 400-episode run (448 episodes:
whole batches of 64) on one thread here.
"""

from __future__ import annotations

import argparse
import csv
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from hut_mj.evaluation.experiments import finished_run
from hut_mj.outputs import save_figure, write_json
from rl.flocking import DPERConfig
from rl.train import train_flocking

VARIANTS = {"default": {}, "alpha0.3": {"alpha": 0.3}, "alpha1.0": {"alpha": 1.0},
            "beta1.0": {"beta0": 1.0},
            "small": {"critic_buffer_size": 20_000, "actor_buffer_size": 5_000}}


def read_rows(run_dir: Path) -> dict[str, np.ndarray]:
    with open(run_dir / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return {key: np.array([float(r[key]) for r in rows]) for key in rows[0]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=400)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", default=",".join(VARIANTS))
    parser.add_argument("--runs-dir", default="runs/dper-sweep")
    parser.add_argument("--out", default="out/dper-sweep")
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args(argv)
    only = [v for v in args.only.split(",") if v]
    unknown = [v for v in only if v not in VARIANTS]
    if unknown:
        parser.error(f"unknown variants {', '.join(unknown)}; choose from {', '.join(VARIANTS)}")
    if args.episodes < 200:
        parser.error(f"--episodes {args.episodes} is too short: the curve logs every 100 "
                     "episodes after a warm-up; use 200 or more")

    runs = Path(args.runs_dir) / f"{args.episodes}ep-seed{args.seed}"
    configs = {name: replace(DPERConfig(seed=args.seed, episodes=args.episodes), **changes)
               for name, changes in VARIANTS.items()}
    for name in only:
        if not finished_run(runs / name, configs[name]):
            print(f"training {name} ({args.episodes} episodes, seed {args.seed})", flush=True)
            train_flocking("cacer-dper", configs[name], runs / name, threads=args.threads)
    missing = [name for name in VARIANTS if not finished_run(runs / name, configs[name])]
    if missing:
        print(f"not all variants are trained yet ({', '.join(missing)} missing); "
              "no table written")
        return 0

    rows = {name: read_rows(runs / name) for name in VARIANTS}
    base = rows["default"]
    table = {}
    for name, r in rows.items():
        gap = r["gave"] - base["gave"]
        late = r["episode"] >= args.episodes / 2
        table[name] = dict(changes=VARIANTS[name], episodes=r["episode"].tolist(),
                           gave=r["gave"].tolist(), final_gave=float(r["gave"][-1]),
                           gap_to_default_mean=float(gap.mean()),
                           gap_to_default_second_half=float(gap[late].mean()),
                           rows_ahead=int(np.sum(gap > 0)), rows=int(gap.size),
                           positive_fraction_mean=float(r["positive_fraction"].mean()),
                           is_weight_final=float(r["is_weight"][-1]),
                           actor_kept_final=float(r["actor_kept_fraction"][-1]),
                           wall_seconds=float(r["wall_seconds"][-1]))
    result = dict(seed=args.seed, episodes=args.episodes, variants=table)
    out = Path(args.out)
    write_json(out / "dper_sweep.json", result)
    _plot(result, out / "dper_sweep.png")
    print(f"{'variant':10} {'final GAve':>11} {'gap to default':>15} {'2nd half':>9} "
          f"{'rows ahead':>11} {'positive d':>11} {'IS weight':>10}")
    for name, t in table.items():
        print(f"{name:10} {t['final_gave']:11.3f} {t['gap_to_default_mean']:+15.3f} "
              f"{t['gap_to_default_second_half']:+9.3f} {t['rows_ahead']:>5} / {t['rows']:<3} "
              f"{t['positive_fraction_mean']:11.3f} {t['is_weight_final']:10.3f}")
    return 0


def _plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4))
    for name, t in result["variants"].items():
        ax.plot(t["episodes"], t["gave"], marker="o", ms=3, label=name)
    ax.set(xlabel="training episodes", ylabel="GAve (last 100 episodes)",
           title=f"CACER-DPER replay knobs, seed {result['seed']}, {result['episodes']} episodes")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
