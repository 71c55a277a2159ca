"""The mission as a multi-agent environment (docs/marl.md): the PettingZoo views, the weapon
allocation (its planner constraint, its runtime hook, the paper's reward term by term, its
environment), the shipped allocator's guard, and the mission experiments on Ray."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pettingzoo = pytest.importorskip("pettingzoo", reason="the marl extra (pip install -e '.[marl]')")
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

from hut_mj.mission import allocation  # noqa: E402
from hut_mj.mission.allocation import (  # noqa: E402
    ARMED, KEEP, SUPPRESS, AllocationReward, consistent, losses_term, targets_term, weapons_enough)
from hut_mj.mission.executor import MissionConfig  # noqa: E402
from hut_mj.suite import mission as mission_suite  # noqa: E402
from hut_mj.suite.mission_view import AIRCRAFT, UNIT  # noqa: E402

#: A scenario whose mission strikes both targets, one of them twice (a miss, then a replan), and
#: succeeds (396 s, 5 missiles): the equivalence tests' mission.
SEED = 2001


def _observation(seed: int = SEED):
    from hut_mj import suite

    return suite.load("mission", "hut", task_kwargs={"random": seed}).reset().observation


# ---------------------------------------------------------------------------- setpoint view


def test_the_setpoint_view_passes_pettingzoos_api_and_seed_tests():
    from hut_mj.suite.marl import MissionParallelEnv

    parallel_api_test(MissionParallelEnv(), num_cycles=200)
    parallel_seed_test(lambda: MissionParallelEnv(), num_cycles=30)


def test_the_setpoint_views_observations_are_the_suites_seen_from_each_aircraft():
    from hut_mj.suite.marl import AGENTS, OBSERVATION_SIZE, OWN, MissionParallelEnv

    env = MissionParallelEnv()
    observations, _ = env.reset(seed=5)
    raw = env._vector._observation
    aircraft = raw["aircraft"][0]
    for i, agent in enumerate(AGENTS):
        o = observations[agent]
        assert o.shape == (OBSERVATION_SIZE,) and o.dtype == np.float32
        assert o[0] == pytest.approx(aircraft[i, AIRCRAFT["x"]] / 1e4, abs=1e-6)
        assert o[8] == pytest.approx(aircraft[i, AIRCRAFT["missiles"]] / 2.0)
        j = (i + 1) % len(AGENTS)  # the first teammate is the next one in team order (skipping itself)
        first = 0 if i != 0 else 1
        mate = [k for k in range(len(AGENTS)) if k != i][0]
        assert o[OWN] == pytest.approx((aircraft[mate, 0] - aircraft[i, 0]) / 1e4, abs=1e-6)
        del j, first
    units = OWN + 6 * (len(AGENTS) - 1)
    inactive = raw["units"][0, :, UNIT["active"]] == 0
    assert inactive.any()  # the pop-up slots
    rows = observations["MAV"][units:units + 7 * len(inactive)].reshape(-1, 7)
    assert np.all(rows[inactive] == 0.0)


def test_the_vector_setpoint_view_flies_each_copy_as_the_single_view():
    from hut_mj.suite.marl import AGENTS, MissionParallelEnv, MissionParallelVectorEnv

    vector = MissionParallelVectorEnv(3, seed=20)
    single = MissionParallelEnv()
    rng = np.random.default_rng(0)
    actions = [{a: np.stack([vector.action_space(a).sample() for _ in range(3)]) for a in AGENTS} for _ in range(4)]
    del rng
    obs, _ = vector.reset(seed=20)
    for copy in (0, 2):
        one, _ = single.reset(seed=20 + copy)
        assert all(np.array_equal(one[a], obs[a][copy]) for a in AGENTS)
    seen = [obs]
    for step in actions:
        seen.append(vector.step(step)[0])
    for copy in (0, 2):
        single.reset(seed=20 + copy)
        for k, step in enumerate(actions):
            one = single.step({a: step[a][copy] for a in AGENTS})[0]
            assert all(np.array_equal(one[a], seen[k + 1][a][copy]) for a in AGENTS)


# ---------------------------------------------------------------------------- option view


def test_the_option_view_passes_pettingzoos_api_and_seed_tests():
    from hut_mj.mission.options import MissionOptionEnv

    parallel_api_test(MissionOptionEnv(), num_cycles=40)
    parallel_seed_test(lambda: MissionOptionEnv(), num_cycles=8)


def test_options_are_masked_by_capability_and_carried_out_by_the_runtime():
    from hut_mj.mission.options import OPTIONS, MissionOptionEnv

    env = MissionOptionEnv()
    _, infos = env.reset(seed=3)
    mask = {a: infos[a]["action_mask"] for a in env.agents}
    assert not mask["UAVzd1"][OPTIONS.index("search TL1")]  # a UAV_ZD has no wide-area sensor
    assert not mask["UAVz1"][OPTIONS.index("strike CT1")]   # a UAV_Z no missile
    assert mask["MAV"][OPTIONS.index("strike SAM2")] and mask["UAVz1"][OPTIONS.index("search TL3")]
    goto = OPTIONS.index("goto TL3")
    observations, *_ = env.step({a: goto if a == "UAVz2" else 0 for a in env.agents})
    override = env.mission.overrides["UAVz2"]
    assert override.command.kind == "goto" and override.command.source == "option"
    assert override.point == env.mission.knowledge.place_xy["TL3"]
    assert observations["UAVz2"][-len(OPTIONS) + goto] == 1.0
    assert any(m.text == "UAVz2 starts its option goto TL3" for m in env.mission.log)
    env.step({a: goto if a == "UAVz2" else 0 for a in env.agents})  # the same option goes on
    assert env.mission.overrides["UAVz2"] is override
    env.step({a: 0 for a in env.agents})  # back to the plan
    assert "UAVz2" not in env.mission.overrides


def test_the_option_view_given_the_plans_choices_flies_the_runtimes_mission():
    from hut_mj.mission.options import PLAN, MissionOptionEnv
    from hut_mj.mission.run import fly

    from hut_mj.mission.fanout import without_wall_clock

    env = MissionOptionEnv()
    env.reset(seed=SEED)
    while env.agents:
        env.step({a: PLAN for a in env.agents})
    assert without_wall_clock(env.outcome) == without_wall_clock(fly(SEED).to_dict(log=False))


# ---------------------------------------------------------------------------- the planner's constraint


def _world(attack=None):
    from hut_mj.mission.executor import NAMES
    from hut_mj.mission.planning import Knowledge, Replanner
    from hut_mj.suite.mission_view import MissionView
    from planner.hut import hut_social_rules

    planner = Replanner(hut_social_rules(), 100_000, 20_000)
    return planner.plan(MissionView(_observation()), 0.0, "start", Knowledge.at_base(NAMES), NAMES, first=True,
                        attack=attack)


def _weapons(record) -> list[str]:
    return [a.label for a in record.plan.actions if a.name in ("strike", "suppress")]


def test_the_planner_keeps_an_allocation_made_outside_it():
    assert _weapons(_world()) == ["strike(UAVzd1, CT1)", "strike(UAVzd2, CT2)"]  # by cost: no suppression
    forced = _world({"CT1": ("suppress", frozenset({"MAV"}))})
    assert "suppress(MAV, TL2)" in _weapons(forced) and not forced.dropped  # CT1 is at TL2
    assert forced.attack == {"CT1": ("suppress", frozenset({"MAV"}))}
    kept = _world({"CT1": ("strike", frozenset()), "CT2": ("strike", frozenset())})
    assert not [w for w in _weapons(kept) if w.startswith("suppress")]
    # a UAV_Z has no missile: the choice cannot be carried out, the planner's own stands
    dropped = _world({"CT1": ("suppress", frozenset({"UAVz1"}))})
    assert dropped.dropped == {"CT1": ("suppress", frozenset({"UAVz1"}))} and dropped.attack == {}
    assert _weapons(dropped) == _weapons(_world())


def test_a_target_spec_refuses_an_unknown_attack():
    from planner.errors import DomainError
    from planner.hut import TargetSpec

    with pytest.raises(DomainError, match="attack must be one of any, strike, suppress"):
        TargetSpec("CT1", "TL1", attack="bomb")
    with pytest.raises(DomainError, match="needs the aircraft that may suppress"):
        TargetSpec("CT1", "TL1", attack="suppress")


def test_the_teams_choice_and_the_plans():
    strike, by_mav = ("strike", frozenset()), ("suppress", frozenset({"MAV"}))
    assert consistent(strike, strike) and consistent(("suppress", frozenset({"MAV", "UAVzd2"})), by_mav)
    assert not consistent(strike, by_mav) and not consistent(("suppress", frozenset({"UAVzd2"})), by_mav)
    assert not consistent(by_mav, strike)


# ---------------------------------------------------------------------------- the reward, term by term


def _with(observation, **changes):
    out = {k: np.array(v, float, copy=True) for k, v in observation.items()}
    for key, (index, value) in changes.items():
        out[key][index] = value
    return out


def test_the_weapons_term_rewards_enough_missiles_once_per_target_when_it_is_struck():
    first = _observation()
    reward = AllocationReward()
    assert reward.weapons(first, set()) == 0.0
    assert reward.weapons(first, {"CT1"}) == allocation.ENOUGH_WEAPONS  # 6 missiles for 4 hits
    assert reward.weapons(first, {"CT1"}) == 0.0                         # once per target
    short = _with(first, aircraft=((slice(None), AIRCRAFT["missiles"]), 0.0))
    short["aircraft"][0, AIRCRAFT["missiles"]] = 2.0                      # 2 left, 4 needed
    assert not weapons_enough(__import__("hut_mj.suite.mission_view", fromlist=["MissionView"]).MissionView(short))
    assert reward.weapons(short, {"CT1", "CT2"}) == allocation.SHORT_OF_WEAPONS
    hit = _with(short, units=((0, UNIT["hits"]), 1.0))
    hit["units"][1, UNIT["alive"]] = 0.0                                 # CT2 down, CT1 needs one
    from hut_mj.suite.mission_view import MissionView

    assert weapons_enough(MissionView(hit))


def test_the_threat_term_punishes_with_the_shoot_down_probability():
    first = _observation()
    safe = _with(first, aircraft=((slice(None), AIRCRAFT["threat"]), 0.0))
    assert sum(AllocationReward(seed=s).threat(safe) for s in range(20)) == 0.0
    certain = _with(first, aircraft=((slice(None), AIRCRAFT["threat"]), 1.0))
    assert AllocationReward().threat(certain) == 5 * allocation.THREAT_PUNISHMENT
    half = _with(first, aircraft=((slice(None), AIRCRAFT["threat"]), 0.5))
    p = float(mission_suite.geometry.shoot_down_probability(np.array([0.5]), 1.0, mission_suite.EXPOSURE)[0])
    draws = [AllocationReward(seed=s).threat(half) / allocation.THREAT_PUNISHMENT for s in range(400)]
    assert np.mean(draws) == pytest.approx(5 * p, abs=4 * np.sqrt(5 * p / 400))
    dead = _with(certain, aircraft=((slice(None), AIRCRAFT["alive"]), 0.0))
    assert AllocationReward().threat(dead) == 0.0  # the lost are not punished


def test_the_outcome_terms_count_targets_destroyed_and_aircraft_lost():
    first = _observation()
    down = _with(first, units=((0, UNIT["alive"]), 0.0))
    assert targets_term(first, down) == allocation.TARGET_DESTROYED and targets_term(down, down) == 0.0
    sam = _with(first, units=((2, UNIT["alive"]), 0.0))
    assert targets_term(first, sam) == 0.0  # a SAM site destroyed earns nothing in itself
    uav = _with(first, aircraft=((1, AIRCRAFT["alive"]), 0.0))
    mav = _with(uav, aircraft=((0, AIRCRAFT["alive"]), 0.0))
    assert losses_term(first, uav) == allocation.UAV_LOST
    assert losses_term(uav, mav) == allocation.MAV_LOST and losses_term(mav, mav) == 0.0


def test_the_reward_sums_its_terms_and_keeps_their_totals():
    first = _observation()
    down = _with(first, units=((0, UNIT["alive"]), 0.0))
    reward = AllocationReward()
    total = reward(first, down, {"CT1"})
    assert total == allocation.TARGET_DESTROYED + allocation.ENOUGH_WEAPONS + reward.totals["threat"]
    assert set(reward.totals) == set(allocation.TERMS) and sum(reward.totals.values()) == total


# ---------------------------------------------------------------------------- the allocation environment


def _plans_choices(info) -> dict[str, int]:
    plan = info["decision"]["plan"]
    return {a: SUPPRESS if a in plan[1] else KEEP for a in ARMED}


def test_the_allocation_view_given_the_plans_choices_flies_the_runtimes_mission():
    from hut_mj.mission.allocation_env import AllocationEnv
    from hut_mj.mission.run import fly

    env = AllocationEnv(random_events=False)
    _, infos = env.reset(seed=SEED)
    decisions = []
    while env.agents:
        decisions.append(infos["MAV"]["decision"])
        _, _, _, _, infos = env.step(_plans_choices(infos["MAV"]))
    from hut_mj.mission.fanout import without_wall_clock

    assert [d["target"] for d in decisions] == ["CT1", "CT2"] and decisions[0]["time"] == 311.0
    runtime = fly(SEED)
    mission = env.mission.outcome
    # the same mission; a decided target is kept fixed in later replans, so their searches are
    # smaller (fewer nodes) for the same plans
    ours, theirs = (without_wall_clock(r.to_dict(log=False)) for r in (mission, runtime))
    for figures in (ours, theirs):
        for plan in figures["plans"]:
            del plan["nodes"]
    assert ours == theirs
    assert np.array_equal(mission.tracks, runtime.tracks)
    def said(run):
        return [(m.time, m.kind, m.text.split(" nodes")[0].rsplit(", ", 1)[0] if m.kind in ("plan", "replan")
                 else m.text) for m in run.log if m.kind != "allocation"]

    assert said(mission.run) == said(runtime.run)
    assert all(r["outcome"] == "kept" for r in mission.run.allocator.records)


def test_a_learned_choice_against_the_plans_replans_the_mission():
    from hut_mj.mission.allocation_env import AllocationEnv

    env = AllocationEnv(random_events=False)
    _, infos = env.reset(seed=SEED)
    assert infos["MAV"]["decision"]["plan"] == ["strike", []]
    env.step({"MAV": SUPPRESS, "UAVzd1": KEEP, "UAVzd2": SUPPRESS})  # MAV or UAVzd2 suppresses SAM2 first
    run = env.mission.run
    record = run.allocator.records[0]
    assert record["choice"] == ["suppress", ["MAV", "UAVzd2"]] and record["outcome"] == "replanned"
    assert run.attack["CT1"] == ("suppress", frozenset({"MAV", "UAVzd2"}))
    assert run.plans[-1].trigger == "the allocation of CT1: suppress first (MAV or UAVzd2)"
    suppress = [r for r in run.current if r.action.name == "suppress"]
    assert suppress and suppress[0].action.args == (suppress[0].action.args[0], "TL2")
    assert suppress[0].action.args[0] in ("MAV", "UAVzd2")


@pytest.mark.slow
def test_the_allocation_view_passes_pettingzoos_api_and_seed_tests():
    from hut_mj.mission.allocation_env import AllocationEnv

    parallel_api_test(AllocationEnv(random_events=False), num_cycles=5)
    parallel_seed_test(lambda: AllocationEnv(random_events=False), num_cycles=3)


def test_the_vector_allocation_view_refuses_bad_answers():
    from hut_mj.mission.allocation_env import AllocationVectorEnv

    env = AllocationVectorEnv(2, seed=0)
    with pytest.raises(ValueError, match="num_envs must be an integer >= 1"):
        AllocationVectorEnv(0)
    env._missions = [None, None]
    with pytest.raises(ValueError, match="must answer for every agent"):
        env._votes({"MAV": [0, 0]})
    with pytest.raises(ValueError, match=r"must be 0 \(keep\) or 1 \(suppress\)"):
        env._votes({a: [0, 2] for a in ARMED})
    with pytest.raises(ValueError, match="one answer per copy"):
        env._votes({a: [0] for a in ARMED})


# ---------------------------------------------------------------------------- the shipped allocator

SHIPPED = Path(__file__).resolve().parents[1] / "rl" / "checkpoints" / "allocation.pt"


def test_train_allocation_trains_a_run_reuses_it_and_ships_only_a_policy(tmp_path):
    """scripts/train_allocation.py end to end on two steps of two missions: the run's files, a
    policy that loads and answers as the run recorded, the finished run reused, --ship's refusal.
    (Not capsys: skrl's logger keeps the stream it was imported under, which capsys closes.)"""
    import contextlib
    import importlib.util
    import io

    from hut_mj.mission.allocation_policy import load_policy

    spec = importlib.util.spec_from_file_location("train_allocation", SHIPPED.parents[2] / "scripts" / "train_allocation.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    args = ["--seeds", "3", "--steps", "2", "--num-envs", "2", "--runs-dir", str(tmp_path / "runs")]
    assert script.main(args + ["--out", str(tmp_path / "out")]) == 0
    run = tmp_path / "runs" / "allocation-seed3"
    curve = json.loads((run / "curve.json").read_text())
    assert curve["config"]["steps"] == 2 and curve["missions"] and curve["config"]["seed"] == 3
    assert all(m["scenario"] >= 230_000 for m in curve["missions"])  # the run's own training scenarios
    policy = load_policy(run / "policy.pt")
    for agent in ARMED:
        got = [policy.probabilities({agent: np.array(x, np.float32)})[agent]
               for x in curve["reference"][agent]["observations"]]
        assert got == pytest.approx(curve["reference"][agent]["p_suppress"], abs=1e-5)
    assert (tmp_path / "out" / "allocation_curves.png").stat().st_size > 0
    said = io.StringIO()
    with contextlib.redirect_stderr(said):
        assert script.main(args) == 0
        with pytest.raises(SystemExit):
            script.main(["--ship", str(tmp_path)])
        with pytest.raises(SystemExit):
            script.main(["--seeds", "3-4"] + args[2:] + ["--ship", "best"])  # seed 4 is not trained
    assert "seed 3: reusing" in said.getvalue() and "no policy.pt there" in said.getvalue()
    assert "run seed 4 is not finished" in said.getvalue()
    script.SHIPPED = tmp_path / "shipped.pt"  # not the project's checkpoint
    assert script.main(args + ["--ship", "best"]) == 0
    assert script.SHIPPED.read_bytes() == (run / "policy.pt").read_bytes()


def test_the_shipped_allocator_is_run_seed_1_and_answers_as_it_was_trained():
    from hut_mj.mission.allocation_policy import load_policy
    from hut_mj.mission.allocation_train import AllocationTrainConfig, config_dict

    policy = load_policy()
    assert policy.meta["path"] == str(SHIPPED)
    # the documented run: `scripts/train_allocation.py --seeds 0-2 --ship best` with the default
    # configuration chose seed 1 (docs/marl.md)
    assert policy.meta["config"] == config_dict(AllocationTrainConfig(seed=1))
    reference = policy.meta["progress"]["reference"]
    for agent in ARMED:
        got = [policy.probabilities({agent: np.array(x, np.float32)})[agent] for x in reference[agent]["observations"]]
        assert got == pytest.approx(reference[agent]["p_suppress"], abs=1e-5)


def test_the_shipped_allocator_flies_a_mission():
    from hut_mj.mission.run import fly

    result = fly(SEED, MissionConfig(allocator="learned"), until=320)
    records = result.run.allocator.records
    assert records and records[0]["decision"]["target"] == "CT1"
    assert set(records[0]["answers"]) == set(ARMED)
    assert any(m.kind == "allocation" for m in result.run.log)


def test_bad_allocators_are_refused_before_anything_flies(tmp_path, capsys):
    from hut_mj import cli
    from hut_mj.mission.run import check_config

    with pytest.raises(ValueError, match="unknown allocator 'bogus'; choose planner or learned"):
        check_config(MissionConfig(allocator="bogus"))
    with pytest.raises(ValueError, match="no such file"):
        check_config(MissionConfig(allocator=str(tmp_path / "none.pt")))
    assert cli.main(["mission", "--allocator", "bogus", "--out", str(tmp_path)]) == 2
    assert "unknown allocator 'bogus'" in capsys.readouterr().err
    assert cli.main(["experiment", "allocation", "--seeds", "7000", "--out", str(tmp_path)]) == 2
    assert "--seeds must list at least 2 distinct scenarios" in capsys.readouterr().err
    with pytest.raises(SystemExit) as done:
        cli.main(["experiment", "mission", "--allocator", "planner", "--out", str(tmp_path)])
    assert done.value.code == 2 and "--allocator is a flag of hut experiment allocation" in capsys.readouterr().err
    assert cli.main(["experiment", "allocation", "--allocator", "planner", "--out", str(tmp_path)]) == 2
    assert "the learned condition needs a learned allocator" in capsys.readouterr().err


# ---------------------------------------------------------------------------- experiments on Ray


def test_mission_experiments_on_ray_equal_the_serial_ones():
    ray = pytest.importorskip("ray", reason="the ray extra")
    from hut_mj import scaleout
    from hut_mj.mission import fanout

    conditions = {"planned": fanout.Condition((11, 12), "planned", MissionConfig(), random_events=True),
                  "heuristic": fanout.Condition((11, 12), "heuristic")}
    handed = {}
    serial = fanout.fly_conditions(conditions, progress=False,
                                   on_result=lambda name, seeds, flown: handed.setdefault(name, (seeds, flown)))
    assert {name: (seeds, len(flown)) for name, (seeds, flown) in handed.items()} == \
        {"planned": ((11, 12), 2), "heuristic": ((11, 12), 2)}
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
             runtime_env={"env_vars": scaleout.thread_environment(1)})
    try:
        fanned = fanout.fly_conditions(conditions, ray=scaleout.RayOptions(), chunk=1, progress=False)
    finally:
        ray.shutdown()
    for name in conditions:
        assert [fanout.without_wall_clock(r.to_dict()) for r in fanned[name]] == \
            [fanout.without_wall_clock(r.to_dict()) for r in serial[name]]
        assert [r.seed for r in fanned[name]] == [11, 12]
        assert all(np.array_equal(a.tracks, b.tracks) for a, b in zip(fanned[name], serial[name]))
    assert json.dumps(fanout.without_wall_clock(serial["planned"][0].to_dict()))  # JSON-ready


def test_the_mode_experiment_on_ray_keeps_its_missions_in_its_store(tmp_path, monkeypatch):
    """With --ray the missing missions fly as tasks (here: a stand-in for Ray that flies each
    mission 20 s) and are kept in the store, what the operators did with them; --resume then
    flies nothing again."""
    from dataclasses import replace

    from hut_mj.mission import fanout, modes
    from hut_mj.mission.run import fly

    asked = []

    def on_ray(conditions, ray=None, progress=True, on_result=None):
        asked.append({mode: c.seeds for mode, c in conditions.items()})
        done = {mode: [fanout.Flown.of(fly(s, replace(c.config, mode=mode), random_events=c.random_events,
                                           operator=operator, until=20))
                       for s, operator in zip(c.seeds, c.operators)] for mode, c in conditions.items()}
        for mode, flown in done.items():
            on_result(mode, conditions[mode].seeds, flown)
        return done

    monkeypatch.setattr(modes, "fly_conditions", on_ray)
    monkeypatch.setattr(modes, "fly_batch", lambda *a, **k: pytest.fail("flew in this process"))
    ray = object()  # only passed on to fly_conditions
    modes.run(operators=1, episodes=1, out_dir=tmp_path, progress=False, ray=ray)
    assert asked == [{mode: (modes.MODES_SEED,) for mode in modes.ORDER}]
    for mode in modes.ORDER:
        held = json.loads((tmp_path / "missions" / mode / f"{modes.MODES_SEED}.json").read_text())
        assert set(fanout.OPERATOR_STATS) <= set(held["figures"]["operator"])
    modes.run(operators=1, episodes=1, out_dir=tmp_path, progress=False, ray=ray, resume=True)
    assert len(asked) == 1


def test_a_mission_flown_elsewhere_keeps_what_its_operator_did():
    import pickle

    from hut_mj.mission import fanout
    from hut_mj.mission.operators import population
    from hut_mj.mission.run import fly

    operator = population(1, 4000)[0]
    operator.reset(11)
    result = fly(11, MissionConfig(mode="mixed"), random_events=True, operator=operator, until=150)
    here = fanout.operator_figures(result)
    assert {k: here[k] for k in fanout.OPERATOR_STATS} == {k: float(v) for k, v in operator.stats.items()
                                                           if k in fanout.OPERATOR_STATS}
    assert here["trust_end"] == float(operator.trust.value)
    flown = pickle.loads(pickle.dumps(fanout.Flown.of(result)))  # as it comes back from a Ray task
    assert fanout.operator_figures(flown) == here
    assert sum(here[k] for k in fanout.OPERATOR_STATS) > 0  # it did something in 150 s
    assert fanout.operator_figures(fanout.Flown.of(fly(11, MissionConfig(), until=30))) is None
