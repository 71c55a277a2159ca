"""The renderers of ``scripts/figures.py`` for the weapon allocation (docs/marl.md): the comparison
``hut experiment allocation`` and the learning curves of ``scripts/train_allocation.py``. Pure
functions of the stored JSON, as ``figure_tables`` (kept apart: that module is at its size limit)."""

from __future__ import annotations

from figure_tables import pm, rate, signed, table

#: The comparison's conditions, in the order shown.
ALLOCATORS = (("planner", "planner (by cost)"), ("learned", "learned (MAPPO)"), ("heuristic", "heuristic"))
EVENTS = ("random events", "no events")


def _learned_minus_planner(p: dict) -> str:
    """Success, missiles fired and aircraft lost of a paired ``learned - planner`` difference."""
    return (f"success {signed(p['success']['mean'], p['success']['se'])}, missiles fired "
            f"{signed(p['missiles_fired']['mean'], p['missiles_fired']['se'])}, aircraft lost "
            f"{signed(p['aircraft_lost']['mean'], p['aircraft_lost']['se'])}")


def allocation_readme(data: dict) -> str:
    f = data["result"]
    rows = []
    for events in EVENTS:
        for name, label in ALLOCATORS:
            c = f["conditions"][f"{name}, {events}"]
            a = c["allocation"]
            t = c["time_successful"]
            rows.append([f"{label}, {events}", rate(c["successes"], c["missions"]), pm(t["mean"], t["std"]),
                         f"{c['missiles_fired']['mean']:.2f}", f"{c['aircraft_lost']:.2f}",
                         "-" if name == "heuristic" else f"{a['suppressions']:.2f}",
                         f"{a['decisions']:.2f} ({100 * a['suppress_share']:.0f} %)" if name == "learned" else "-"])
    seeds = f["seeds"]
    lines = []
    for events in EVENTS:
        p = f["paired"][events]["learned - planner"]
        lines.append(f"{events}: {_learned_minus_planner(p)}, mission time "
                     f"{signed(p['mission_time']['mean'], p['mission_time']['se'], 0)} s")
    return (f"`hut experiment allocation --seeds {seeds[0]}-{seeds[-1]}` on {len(seeds)} held-out scenarios "
            f"(the same in every condition; allocator `{f['allocator']}`):\n\n"
            + table(["condition", "success", "mission time of successes (s)", "missiles fired", "aircraft lost",
                     "suppressions flown", "decisions per mission (suppress)"], rows)
            + "\n\nLearned minus planner, paired on the same scenarios (+- standard error):\n\n"
            + "\n".join(f"- {line}" for line in lines) + "\n")


def allocation_run_line(data: dict) -> str:
    """One line: a training run's policy (``--allocator FILE.pt``) against the planner's allocation."""
    f = data["result"]
    parts = []
    for events in EVENTS:
        p = f["paired"][events]["learned - planner"]
        a = f["conditions"][f"learned, {events}"]["allocation"]
        parts.append(f"{events}: {_learned_minus_planner(p)} ({100 * a['suppress_share']:.0f} % of decisions suppress)")
    seeds = f["seeds"]
    return (f"`hut experiment allocation --seeds {seeds[0]}-{seeds[-1]} --allocator {f['allocator']}`, minus the "
            f"planner, paired on the {len(seeds)} held-out scenarios: " + "; ".join(parts) + ".\n")


def _part(missions: list[dict]) -> dict[str, float]:
    suppress = [x for m in missions for x in m["suppress"]]
    return {"return": sum(m["return"] for m in missions) / len(missions),
            "success": sum(m["success"] for m in missions) / len(missions),
            "suppress": sum(suppress) / len(suppress) if suppress else float("nan")}


def allocation_curves(data: dict) -> str:
    f = data["result"]
    rows = []
    for seed, run in f["runs"].items():
        missions = run["missions"]
        n = min(f["window"], len(missions) // 2)  # a short run: its halves
        first, last = _part(missions[:n]), _part(missions[-n:])
        rows.append([seed, f"{len(missions)}", f"{run['wall_seconds'] / 60:.0f}",
                     f"{first['return']:.1f} -> {last['return']:.1f}",
                     f"{first['success']:.2f} -> {last['success']:.2f}",
                     f"{first['suppress']:.2f} -> {last['suppress']:.2f}"])
    config = next(iter(f["runs"].values()))["config"]
    return (f"`python scripts/train_allocation.py --seeds {','.join(f['runs'])}`: skrl MAPPO, {config['steps']} steps "
            f"x {config['num_envs']} missions side by side per run (training scenarios, random events on); the first "
            f"and the last {f['window']} missions of each run (of a run shorter than {2 * f['window']}, its first and "
            "last halves):\n\n"
            + table(["run seed", "missions", "wall (min)", "allocation reward per mission", "success",
                     "decisions that suppress"], rows) + "\n")
