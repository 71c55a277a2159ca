"""Serial against Ray on this machine: a 4-seed training sweep and a followers evaluation sweep,
side by side in one run, with the results checked equal.

    python scripts/scaleout_bench.py [--json FILE] [--num-cpus N] [--episodes 32]

Training: ``hut train flocking --algo ddpg --seeds 0-3`` as units (``rl.train.train_unit``),
serially (each run with every core, as ``hut train`` runs) and as Ray tasks on a local Ray of
``--num-cpus`` cores (one core and one thread each). Each run is short but does learn: 48
episodes of 8 copies, 640 transitions of warm-up, 2 updates per batched step (about 1,100
updates of the paper's 512-512-256 networks), so its cost is what a real run's is made of. Evaluation: ``hut compare followers`` of
greedy, imitation and mpc over the three heading conditions (9 units). Ray's start-up is
timed apart. The units are independent, so on a cluster the sweep's wall time is about the
longest unit's once there is a core per unit.
"""

from __future__ import annotations

import argparse
import os
import time

from hut_mj.evaluation import followers
from hut_mj.outputs import write_json
from hut_mj.scaleout import RayOptions, Unit, require_ray, run_units, thread_environment
from rl import train
from rl.flocking import FlockingConfig
from rl.runs import config_dict


def sweep_units(episodes: int, threads: int | None) -> list[Unit]:
    return [Unit(f"seed {seed}", train.train_unit,
                 dict(domain="flocking", algo="ddpg", threads=threads,
                      config=config_dict(FlockingConfig(seed=seed, episodes=episodes, num_envs=8,
                                                        warmup=640, updates_per_step=2))))
            for seed in range(4)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", metavar="FILE")
    parser.add_argument("--num-cpus", type=int, default=os.cpu_count())
    parser.add_argument("--episodes", type=int, default=48, help="training episodes per seed")
    parser.add_argument("--eval-episodes", type=int, default=10)
    args = parser.parse_args()
    ray = require_ray()
    names = ["greedy", "imitation", "mpc"]

    t0 = time.perf_counter()
    serial_train = run_units(sweep_units(args.episodes, None), desc="serial sweep")
    serial_train_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    serial_eval = followers.compare(names, episodes=args.eval_episodes)
    serial_eval_s = time.perf_counter() - t0

    t0 = time.perf_counter()
    ray.init(num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False,
             runtime_env={"env_vars": thread_environment(1)})
    startup_s = time.perf_counter() - t0
    try:
        options = RayOptions(cpus_per_unit=1)
        t0 = time.perf_counter()
        ray_train = run_units(sweep_units(args.episodes, None), options, desc="ray sweep")
        ray_train_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        ray_eval = followers.compare(names, episodes=args.eval_episodes, ray=options)
        ray_eval_s = time.perf_counter() - t0
    finally:
        ray.shutdown()

    same_eval = ray_eval["results"] == serial_eval["results"]
    gaps = {name: abs(ray_train[name]["summary"]["final_gave"]
                      - serial_train[name]["summary"]["final_gave"]) for name in serial_train}
    longest = max(r["summary"]["wall_seconds"] for r in ray_train.values())
    result = dict(
        cpus=os.cpu_count(), ray_cpus=args.num_cpus, ray_startup_seconds=startup_s,
        training=dict(units=4, episodes_per_unit=args.episodes, serial_seconds=serial_train_s,
                      ray_seconds=ray_train_s, speedup=serial_train_s / ray_train_s,
                      longest_unit_seconds=longest,
                      final_gave_difference=gaps),
        evaluation=dict(units=len(names) * 3, episodes_per_unit=args.eval_episodes,
                        serial_seconds=serial_eval_s, ray_seconds=ray_eval_s,
                        speedup=serial_eval_s / ray_eval_s, same_results=same_eval))
    for kind in ("training", "evaluation"):
        r = result[kind]
        print(f"{kind}: {r['units']} units, serial {r['serial_seconds']:.1f} s, ray "
              f"{r['ray_seconds']:.1f} s ({r['speedup']:.2f}x; Ray start-up {startup_s:.1f} s apart)")
    print(f"evaluation results equal: {same_eval}; training final GAve differences (serial with "
          f"all cores' threads, Ray with one): {gaps}")
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
