"""A light sweep of CACER-DPER's [design] replay knobs (``rl.flocking.DPERConfig``): runs of
one or more seeds, each paired with the defaults' run of the same seed and length, so on the same
training scenarios (episodes end only at the time limit, so one seed flies the same scenarios in
the same order whatever the learner does; beta anneals over the run's length, so the defaults
are retrained at that length too).

Variants, one knob at a time from the defaults (alpha 0.6, beta0 0.4, memories of 50,000 and
25,000): the priority exponent, which shapes both memories' sampling, at ``alpha0.3`` (nearer
uniform) and ``alpha1.0`` (fully proportional); ``beta1.0``, the full importance-sampling
correction from the start; ``small``, memories of 20,000 (critic) and 5,000 (actor), small
enough to wrap within a short run (the defaults' fill at about 420 and 700 episodes).

Usage: python scripts/dper_sweep.py [--episodes 400] [--seeds 0] [--only NAME,...]
       [--curves-dir DIR] [--runs-dir runs/dper-sweep] [--out out/dper-sweep] [--threads 1]
Trains what is missing in RUNS_DIR/<episodes>ep-seed<N>/<variant> (``--only``: just those
variants and the defaults, e.g. to train two sets side by side), reuses finished runs, and
prints a table per seed and, with several seeds, the paired gaps to the defaults over seeds;
writes OUT/dper_sweep.json and OUT/dper_sweep.png. ``--curves-dir DIR`` shares the runs of
``hut experiment learning-curves`` (its ``--runs-dir``): the defaults' run of seed N is
DIR/cacer-dper-seedN, and CACER's run of the seed, DIR/cacer-seedN, is the second reference
(each variant's paired gap to CACER); both are trained there when missing, with the
configuration learning-curves trains (``curve_config``), so each command reuses the other's runs. About 8 min per
400-episode run on one thread here.
"""

from __future__ import annotations

import argparse
import csv
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from hut_mj.cli import seed_list
from hut_mj.evaluation.experiments import curve_config, finished_run, second_half
from hut_mj.evaluation.stats import confidence_half_width, paired_stats
from hut_mj.outputs import save_figure, write_json
from rl.train import train_flocking

VARIANTS = {"default": {}, "alpha0.3": {"alpha": 0.3}, "alpha1.0": {"alpha": 1.0},
            "beta1.0": {"beta0": 1.0},
            "small": {"critic_buffer_size": 20_000, "actor_buffer_size": 5_000}}


def read_rows(run_dir: Path) -> dict[str, np.ndarray]:
    with open(run_dir / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return {key: np.array([float(r[key]) for r in rows]) for key in rows[0]}


def run_dir(runs: Path, curves: Path | None, name: str, seed: int) -> Path:
    """Where the run of ``name`` and ``seed`` lives: the learning curves' CACER-DPER run of the
    seed for the defaults when ``curves`` is given, else its place in the sweep's directory."""
    if name == "default" and curves is not None:
        return curves / f"cacer-dper-seed{seed}"
    return runs / name


def seed_table(rows: dict[str, dict[str, np.ndarray]],
               cacer: dict[str, np.ndarray] | None = None) -> dict[str, dict]:
    """Each variant of one seed against the defaults' run of the same seed (and against CACER's
    run of that seed, when given: it flies the same scenarios too)."""
    base = rows["default"]
    table = {}
    for name, r in rows.items():
        if not np.array_equal(r["episode"], base["episode"]) or (
                cacer is not None and not np.array_equal(r["episode"], cacer["episode"])):
            raise ValueError(f"the runs of {name} and its reference logged different episodes; train them "
                             "with the same episodes and log_every")
        gap = r["gave"] - base["gave"]
        late = second_half(r["episode"])
        table[name] = dict(episodes=r["episode"].tolist(), gave=r["gave"].tolist(),
                           final_gave=float(r["gave"][-1]), final_gap=float(gap[-1]),
                           gap_to_default_mean=float(gap.mean()),
                           gap_to_default_second_half=float(gap[late].mean()),
                           rows_ahead=int(np.sum(gap > 0)), rows=int(gap.size),
                           positive_fraction_mean=float(r["positive_fraction"].mean()),
                           is_weight_final=float(r["is_weight"][-1]),
                           actor_kept_final=float(r["actor_kept_fraction"][-1]),
                           wall_seconds=float(r["wall_seconds"][-1]))
        if cacer is not None:
            to_cacer = r["gave"] - cacer["gave"]
            table[name].update(gap_to_cacer_final=float(to_cacer[-1]),
                               gap_to_cacer_second_half=float(to_cacer[late].mean()))
    return table


def over_seeds(per_seed: dict[int, dict[str, dict]], names: list[str]) -> dict[str, dict]:
    """Each variant's paired gaps to the defaults over the seeds (one difference per seed)."""
    out = {}
    for name in names:
        runs = [per_seed[seed][name] for seed in per_seed]
        final = np.array([r["final_gave"] for r in runs])
        second = [r["gap_to_default_second_half"] for r in runs]
        out[name] = dict(final_gave=float(final.mean()),
                         final_gave_ci95=float(confidence_half_width(final[:, None])[0]),
                         final_gap=paired_stats([r["final_gap"] for r in runs]),
                         second_half_gap=paired_stats(second),
                         seeds_ahead_second_half=int(np.sum(np.array(second) > 0)), seeds=len(runs))
        if all("gap_to_cacer_final" in r for r in runs):
            out[name].update(cacer_final_gap=paired_stats([r["gap_to_cacer_final"] for r in runs]),
                             cacer_second_half_gap=paired_stats([r["gap_to_cacer_second_half"] for r in runs]))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=400)
    parser.add_argument("--seeds", type=seed_list, default="0", metavar="0-4|0,1,2")
    parser.add_argument("--only", default=",".join(VARIANTS))
    parser.add_argument("--curves-dir", type=Path, default=None, metavar="DIR")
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
    if args.curves_dir is not None and args.curves_dir.exists() and not args.curves_dir.is_dir():
        parser.error(f"--curves-dir {args.curves_dir} is a file; give the runs directory of "
                     "hut experiment learning-curves (where its cacer-dper-seedN runs are), or leave it out")
    names = ["default"] + [v for v in VARIANTS if v in only and v != "default"]

    dirs, cacer = {}, {}
    for seed in args.seeds:
        runs = Path(args.runs_dir) / f"{args.episodes}ep-seed{seed}"
        configs = {name: replace(curve_config("cacer-dper", seed, args.episodes), **VARIANTS[name]) for name in names}
        dirs[seed] = {name: run_dir(runs, args.curves_dir, name, seed) for name in names}
        for name in names:
            if not finished_run(dirs[seed][name], configs[name]):
                print(f"training {name} ({args.episodes} episodes, seed {seed})", flush=True)
                train_flocking("cacer-dper", configs[name], dirs[seed][name], threads=args.threads)
        if args.curves_dir is not None:
            cacer[seed] = args.curves_dir / f"cacer-seed{seed}"
            if not finished_run(cacer[seed], curve_config("cacer", seed, args.episodes)):
                print(f"training the reference CACER ({args.episodes} episodes, seed {seed})", flush=True)
                train_flocking("cacer", curve_config("cacer", seed, args.episodes), cacer[seed], threads=args.threads)

    per_seed = {seed: seed_table({name: read_rows(dirs[seed][name]) for name in names},
                                 read_rows(cacer[seed]) if cacer else None)
                for seed in args.seeds}
    result = dict(seeds=list(args.seeds), episodes=args.episodes,
                  changes={name: VARIANTS[name] for name in names},
                  runs={seed: {name: str(d) for name, d in dirs[seed].items()} for seed in args.seeds},
                  cacer_runs={seed: str(c) for seed, c in cacer.items()},
                  per_seed=per_seed,
                  over_seeds=over_seeds(per_seed, names) if len(args.seeds) > 1 else None)
    out = Path(args.out)
    write_json(out / "dper_sweep.json", result)
    _plot(result, out / "dper_sweep.png")
    for seed, table in per_seed.items():
        print(f"seed {seed}\n{'variant':10} {'final GAve':>11} {'gap to default':>15} {'2nd half':>9} "
              f"{'rows ahead':>11} {'positive d':>11} {'IS weight':>10}")
        for name, t in table.items():
            print(f"{name:10} {t['final_gave']:11.3f} {t['gap_to_default_mean']:+15.3f} "
                  f"{t['gap_to_default_second_half']:+9.3f} {t['rows_ahead']:>5} / {t['rows']:<3} "
                  f"{t['positive_fraction_mean']:11.3f} {t['is_weight_final']:10.3f}")
    if result["over_seeds"]:
        print(f"over seeds {', '.join(map(str, args.seeds))}: paired gap to the defaults, mean +- se")
        for name, o in result["over_seeds"].items():
            if name != "default":
                print(f"{name:10} final GAve {o['final_gave']:.3f} +- {o['final_gave_ci95']:.3f} (95 %), "
                      f"final gap {o['final_gap']['mean']:+.3f} +- {o['final_gap']['se']:.3f}, second half "
                      f"{o['second_half_gap']['mean']:+.3f} +- {o['second_half_gap']['se']:.3f} "
                      f"({o['seeds_ahead_second_half']} / {o['seeds']} seeds ahead)")
        for name, o in result["over_seeds"].items():
            if "cacer_final_gap" in o:
                print(f"{name:10} - CACER of the same seed: final {o['cacer_final_gap']['mean']:+.3f} +- "
                      f"{o['cacer_final_gap']['se']:.3f}, second half {o['cacer_second_half_gap']['mean']:+.3f} "
                      f"+- {o['cacer_second_half_gap']['se']:.3f}")
    return 0


def _plot(result: dict, path: Path) -> None:
    """One seed: GAve against episodes, one line per variant. Several: the mean curve of each
    variant over seeds with its 95 % band, and beside it each variant's paired gap to the
    defaults, seed by seed (thin) and its mean (thick)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {name: f"C{k}" for k, name in enumerate(VARIANTS)}
    seeds = list(result["per_seed"])
    tables = list(result["per_seed"].values())
    names = list(tables[0])
    title = f"CACER-DPER replay knobs, {result['episodes']} episodes"
    if len(seeds) == 1:
        fig, ax = plt.subplots(figsize=(6.4, 4))
        for name, t in tables[0].items():
            ax.plot(t["episodes"], t["gave"], marker="o", ms=3, color=colours[name], label=name)
        ax.set(xlabel="training episodes", ylabel="GAve (last 100 episodes)", title=f"{title}, seed {seeds[0]}")
        ax.grid(alpha=0.3)
        ax.legend()
    else:
        fig, (ax, gap_ax) = plt.subplots(1, 2, figsize=(11, 4))
        episodes = tables[0]["default"]["episodes"]
        for name in names:
            gave = np.array([t[name]["gave"] for t in tables])
            mean, half = gave.mean(0), confidence_half_width(gave)
            ax.plot(episodes, mean, marker="o", ms=3, color=colours[name], label=name)
            ax.fill_between(episodes, mean - half, mean + half, color=colours[name], alpha=0.2)
            if name == "default":
                continue
            gaps = gave - np.array([t["default"]["gave"] for t in tables])
            for row in gaps:
                gap_ax.plot(episodes, row, color=colours[name], alpha=0.35, lw=1)
            gap_ax.plot(episodes, gaps.mean(0), marker="o", ms=3, color=colours[name], lw=2.2,
                        label=f"{name} - default (mean; thin: each seed)")
        gap_ax.axhline(0.0, color="k", lw=0.8)
        fig.suptitle(f"{title}, seeds {', '.join(map(str, seeds))}")
        ax.set(xlabel="training episodes", ylabel="GAve (last 100 episodes)", title="mean and 95 % band over seeds")
        gap_ax.set(xlabel="training episodes", ylabel="paired gap in GAve",
                   title="against the defaults' run of the same seed")
        for a in (ax, gap_ax):
            a.grid(alpha=0.3)
            a.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
