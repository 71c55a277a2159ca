"""Scenario files (hut_mj.suite.scenario): the round trip to the seeded missions bit for bit, the
errors that name the key, the line and the fix, the paper's scenario, teams of 10 aircraft flown
and replanned (in the console too), and the Tacview export read back by an independent parser."""

from __future__ import annotations

import contextlib
import io
import math
import re

import numpy as np
import pytest

from hut_mj.cli import main
from hut_mj.mission.run import fly, fly_batch
from hut_mj.suite.events import Loss
from hut_mj.suite.scenario import (ScenarioError, generate, load_scenario, parse_scenario, resolve, scenario_text,
                                   tile, write_scenario)
from hut_mj.viewer.acmi import AcmiRecorder, Origin, to_local


# ---------------------------------------------------------------------------------- round trip


@pytest.mark.parametrize("seed", [0, 2003])
def test_a_seeded_scenario_written_and_read_back_is_the_same_scenario(tmp_path, seed):
    scenario = generate(seed)
    path = write_scenario(scenario, tmp_path / "s.toml")
    back = load_scenario(path)
    assert back == scenario and scenario_text(back) == path.read_text()
    assert back.layout().names == ("MAV", "UAVz1", "UAVzd1", "UAVz2", "UAVzd2")


def test_flying_the_file_is_flying_the_seed_bit_for_bit(tmp_path):
    """generate, write, read, fly: the same tracks, log and outcome as the seeded mission, with the
    seed's random events, alone and as a batch copy."""
    path = write_scenario(generate(2002), tmp_path / "s.toml")
    scenario = load_scenario(path)
    seeded = fly(2002, random_events=True, until=240)
    filed = fly(2002, random_events=True, until=240, scenario=scenario)
    assert np.array_equal(seeded.tracks, filed.tracks) and np.array_equal(seeded.alive, filed.alive)
    def logged(result):  # every message but its wall-clock planning time
        return [{k: v for k, v in m.to_dict().items() if k != "wall_seconds"} for m in result.run.log]

    assert logged(seeded) == logged(filed)
    assert seeded.events == filed.events and seeded.end == filed.end
    batch = fly_batch([2002], random_events=True, scenario=scenario)[0]
    alone = fly(2002, random_events=True, scenario=scenario)
    assert np.array_equal(batch.tracks, alone.tracks)


@pytest.mark.parametrize("seed", [5006, 5007])
def test_a_file_of_the_seed_plans_on_the_teams_picture_not_on_where_the_file_puts_the_targets(seed):
    """The file says where each target stands (the suite's truth); a team on its picture places
    the targets where it believes them, as on the seeded mission (these seeds' intelligence puts
    a target elsewhere than the truth: before the fix the file's first plan was another)."""
    seeded = fly(seed, random_events=True, until=3)
    filed = fly(seed, random_events=True, until=3, scenario=generate(seed))
    assert filed.run.pictured and filed.run.layout == seeded.run.layout
    assert filed.run.log[0].text == seeded.run.log[0].text
    assert filed.run.plans[0].result.plans[0].actions == seeded.run.plans[0].result.plans[0].actions


# ---------------------------------------------------------------------------------- errors


TEXT = scenario_text(generate(5))


def _line(text: str, needle: str) -> int:
    return text[:text.index(needle)].count("\n") + 1


@pytest.mark.parametrize("change, key, needle, message", [
    (lambda t: t.replace('name = "UAVz1"\nairframe = "uav_z"', 'name = "UAVz1"\nairframe = "uav_q"'),
     r"aircraft\[1\]\.airframe", 'airframe = "uav_q"', r"unknown airframe 'uav_q'; choose one of mav, uav_z, uav_zd"),
    (lambda t: t.replace("[map]\nx = [-20000.0, 20000.0]", "[map]\nx = [-3000.0, 20000.0]"),
     r"location\[0\]", "[[location]]", r"outside the map .*; move it inside or widen \[map\]"),
    (lambda t: t.replace('name = "UAVz2"\nairframe = "uav_z"', 'name = "UAVz2"\nairframe = "uav_zd"'),
     r"aircraft\[3\]\.formation", 'formation = "Formation2"', r"formation 'Formation2' .* has no scout; .*add a uav_z"),
    (lambda t: t.replace('name = "UAVzd1"\nairframe = "uav_zd"', 'name = "UAVzd1"\nairframe = "uav_zd"\nmissiles = 3'),
     r"aircraft\[2\]\.missiles", "missiles = 3", r"UAVzd1 carries 3 missiles but a uav_zd has 2 hardpoints; give "
                                                r"missiles <= 2"),
    (lambda t: t.replace("seed = 5", "seed = 5\nsead = 4"), "sead", "sead = 4", r"unknown key 'sead'"),
    (lambda t: t + '\n[[event]]\nkind = "loss"\ntime = 30.0\naircraft = "UAVz9"\n', r"event\[0\]\.aircraft",
     'aircraft = "UAVz9"', r"names aircraft 'UAVz9', which the team does not have; choose one of MAV"),
    (lambda t: re.sub(r'location = "TL\d"', 'location = "TL7"', t, count=1), r"target\[0\]\.location", 'location = "TL7"',
     r"not a task location; choose one of TL1, TL2, TL3, TL4"),
    (lambda t: t.replace("version = 1", "version = 2"), "version", "version = 2", r"write version = 1"),
])
def test_a_bad_file_is_refused_naming_the_key_the_line_and_the_fix(tmp_path, change, key, needle, message):
    text = change(TEXT)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    line = _line(text, needle)
    with pytest.raises(ScenarioError, match=re.escape(f"{path}:{line}: ") + key + ": .*" + message):
        load_scenario(path)


def test_the_command_line_checks_a_scenario_before_anything_flies(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(TEXT.replace('airframe = "mav"', 'airframe = "f16"'))
    assert main(["scenario", "validate", str(bad)]) == 1
    assert "unknown airframe 'f16'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        main(["mission", "--scenario", str(bad), "--out", str(tmp_path / "m")])
    assert exit_.value.code == 2 and "unknown airframe 'f16'" in capsys.readouterr().err
    assert not (tmp_path / "m").exists()


def test_scenario_new_validate_and_show(tmp_path, capsys):
    out = tmp_path / "ten.toml"
    assert main(["scenario", "new", "--seed", "3", "--packages", "2", "--out", str(out)]) == 0
    assert load_scenario(out) == tile(generate(3), 2)
    assert main(["scenario", "validate", str(out)]) == 0
    assert main(["scenario", "show", str(out), "--plot", str(tmp_path / "map.png")]) == 0
    shown = capsys.readouterr().out
    assert "10 aircraft, 8 task locations, 4 critical targets" in shown and "MAV2: mav, 2 missiles" in shown
    assert (tmp_path / "map.png").stat().st_size > 10_000


# ---------------------------------------------------------------------------------- the paper's


def test_the_paper_scenario_is_shipped_valid_and_laid_out_after_fig_12():
    paper = resolve("paper")
    assert paper.place_names == ("TL1", "TL2", "TL3", "TL4") and len(paper.aircraft) == 5
    assert [t.location for t in paper.target] == ["TL2", "TL3"]
    distance = [math.hypot(p.x - paper.base.x, p.y - paper.base.y) for p in paper.location]
    assert max(distance[:2]) < min(distance[2:])  # TL1, TL2 near; TL3, TL4 beyond
    guarding = [m for m in paper.sam if math.hypot(m.x - paper.location[2].x, m.y - paper.location[2].y) < 1500]
    assert len(guarding) == 2  # TL3 the hardest


# ---------------------------------------------------------------------------------- teams of any size


def test_ten_aircraft_are_planned_by_parts_flown_and_replanned():
    scenario = tile(generate(0), 2)
    result = fly(0, scenario=scenario, events=[Loss(40.0, "UAVzd3")], until=90)
    assert result.names[5:] == ("MAV2", "UAVz3", "UAVzd3", "UAVz4", "UAVzd4") and result.tracks.shape[1] == 10
    first, replan = result.run.plans[0], result.run.plans[1]
    assert first.result.parts is not None and not first.result.parts.fell_back
    assert "UAVzd3" in replan.trigger and replan.result is not None
    assert "UAVzd3" in result.lost and result.end == "stopped"
    assert {a for r in result.run.runs if r.start is not None for a in r.action.agents} >= {"MAV2", "UAVz4"}


def test_more_formations_change_the_team_and_nothing_of_the_enemy(capsys):
    seeded, bigger = generate(4), generate(4, formations=4)
    assert generate(4, formations=2) == seeded
    assert bigger.model_copy(update={"aircraft": seeded.aircraft}) == seeded
    assert bigger.layout().names[5:] == ("UAVz3", "UAVzd3", "UAVz4", "UAVzd4")
    assert bigger.layout().formations == ("Formation1", "Formation2", "Formation3", "Formation4")
    assert len({a.altitude for a in bigger.aircraft}) == 9  # every aircraft at its own altitude
    assert generate(4, formations=1).layout().names == ("MAV", "UAVz1", "UAVzd1")
    for bad in (0, 9, 2.5, True):
        with pytest.raises(ValueError, match="formations must be an integer from 1 to 8"):
            generate(4, formations=bad)
    assert main(["scenario", "new", "--formations", "9"]) == 2
    assert "--formations: must be from 1 to 8" in capsys.readouterr().err


def test_a_larger_team_on_the_seeded_enemy_flies_on_its_picture_and_senses_with_every_aircraft():
    """Eight UAVs beside the MAV: the team plans on its picture (not the ground truth), every
    aircraft's sensor feeds it, and a package without a MAV of its own borrows it."""
    scenario = generate(2001, formations=4)
    result = fly(2001, scenario=scenario, until=120)
    run = result.run
    assert run.pictured and run.picture.names == scenario.layout().names
    assert [s["range"] for s in run.picture.sensors[5:7]] == [2000.0, 1200.0]  # a uav_z's, a uav_zd's
    assert run.plans[0].result.parts is not None
    assert {a for r in run.runs if r.start is not None for a in r.action.agents} >= {"UAVz3", "UAVz4"}


def test_the_console_flies_a_team_of_ten(tmp_path):
    from hut_mj.console.session import ConsoleSession
    from hut_mj.mission.executor import MissionConfig

    scenario = tile(generate(0), 2)
    session = ConsoleSession(0, MissionConfig(mode="mixed"), speed=math.inf, out=tmp_path, scenario=scenario)
    assert [a["name"] for a in session.scenario["team"]][5] == "MAV2"
    for _ in range(30):
        session.step()
    state = session.snapshot()
    assert len(state["aircraft"]) == 10 and {u["name"] for u in state["units"]} >= {"CT3", "CT4", "SAM8"}
    reply = session.submit('{"type": "command", "kind": "hold", "aircraft": "UAVz4"}')
    assert reply.ok, reply.text
    session.stop()


# ---------------------------------------------------------------------------------- Tacview


def _read(path):
    import pyacmi

    acmi = pyacmi.Acmi()
    with contextlib.redirect_stdout(io.StringIO()):  # it prints the global properties it does not model
        acmi.load_acmi(str(path))
    return acmi


def test_the_acmi_file_holds_the_flight_as_flown(tmp_path):
    """An independent reader (pyacmi) finds every aircraft, site and target, one frame a decision,
    positions within a centimetre of the run's tracks, missiles from launcher to target, and the
    mission's events."""
    origin = Origin(36.25, -115.03, 900.0)
    recorder = AcmiRecorder(origin, "test")
    result = fly(0, on_decision=recorder)
    path = recorder.write(tmp_path / "flight.acmi", result.run.log)
    acmi = _read(path)
    assert acmi.reference_latitude == 36.25 and acmi.reference_longitude == -115.03
    planes = {o.get_value("CallSign"): o for o in acmi.objects.values() if o.is_plane}
    assert sorted(planes) == sorted(result.names)
    steps = len(result.tracks)
    assert sorted({t for t in acmi.timeframes if t == round(t)})[:steps] == [float(k) for k in range(steps)]
    for i, name in enumerate(result.names):
        plane = planes[name]
        for k in range(0, steps, 25):
            if not result.alive[k, i]:  # a lost aircraft's object is removed (its wreck is not flown)
                assert plane.removed_at is not None and plane.removed_at <= k
                continue
            x, y = to_local(origin, plane.longitude(float(k)), plane.latitude(float(k)))
            assert abs(x - result.tracks[k, i, 0]) < 0.01 and abs(y - result.tracks[k, i, 1]) < 0.01
            assert abs(plane.altitude(float(k)) - origin.altitude - result.tracks[k, i, 2]) < 0.01
        assert abs(plane.roll(10.0)) <= 45.0 and 0.0 <= plane.yaw(10.0) < 360.0
    names = {o.name for o in acmi.objects.values()}
    assert {"CT1", "CT2", "SAM1", "SAM4", "radar1", "Base", "TL1"} <= names
    missiles = [o for o in acmi.objects.values() if o.is_missile]
    assert len(missiles) == result.missiles_fired > 0
    ids = {o.id: o for o in acmi.objects.values()}
    for missile in missiles:
        assert ids[missile.parent()].is_plane and ids[missile.locked_target()].name in names
        assert missile.removed_at is not None and missile.removed_at > min(missile.data["Name"].keys())
    destroyed = [o for o in acmi.objects.values() if o.name in ("CT1", "CT2") and o.removed_at is not None]
    assert len(destroyed) == result.targets_destroyed
    text = path.read_text()
    assert text.startswith("FileType=text/acmi/tacview\nFileVersion=2.1\n")
    assert text.count("Event=Bookmark|plan: planned") == 1 and "Event=Message|" in text


def test_hut_view_writes_an_acmi_file(tmp_path, capsys):
    out = tmp_path / "view.acmi"
    assert main(["view", "flocking", "follow", "--no-server", "--duration", "5", "--acmi", str(out),
                 "--origin", "10,20"]) == 0
    acmi = _read(out)
    assert acmi.reference_latitude == 10.0 and len([o for o in acmi.objects.values() if o.is_plane]) >= 2
    assert "Tacview file written" in capsys.readouterr().out


def test_a_decoy_is_planned_for_until_its_identification_shows_it():
    """The team does not know a decoy from a target: it plans to neutralise both; the decoy's
    identification shows it (logged), the plan is made again without it, and the mission is won
    on the critical target alone."""
    seeded = generate(0)
    decoy = seeded.model_copy(update={"target": (seeded.target[0], seeded.target[1].model_copy(update={"decoy": True}))})
    scenario = parse_scenario(scenario_text(decoy))
    assert scenario.layout().critical_rows == (0,)
    result = fly(0, scenario=scenario)
    shown = [m for m in result.run.log if m.kind == "event" and m.data.get("decoy")]
    assert [m.data["target"] for m in shown] == ["CT2"]
    replans = [p for p in result.run.plans if "CT2 is a decoy" in p.trigger]
    assert len(replans) == 1 and replans[0].time == shown[0].time
    assert not any(a.name == "strike" and a.args[1] == "CT2" for a in replans[0].plan.actions)
    assert result.targets == 1 and (result.success == (result.targets_destroyed == 1))


# ---------------------------------------------------------------------------------- the other commands


def test_hut_plan_plans_a_scenario_file(tmp_path, capsys):
    assert main(["plan", "--scenario", "paper", "--out", str(tmp_path), "--no-svg"]) == 0
    summary = (tmp_path / "summary.txt").read_text()
    assert summary.startswith("HUT mission (scenario 'paper'), 5 aircraft") and "proved least-cost" in summary


def test_the_mode_experiment_flies_a_scenario_file():
    """hut experiment modes --scenario: the experiment's missions fly the file's world, with the
    experiment's operator (modes.fly_modes)."""
    from hut_mj.mission.executor import MissionConfig
    from hut_mj.mission.modes import MODES_SEED, fly_modes

    paper = resolve("paper")
    results, people, _, seeds = fly_modes(1, 1, MODES_SEED, MissionConfig(), random_events=False, progress=False,
                                          modes=("following",), scenario=paper)
    result = results["following"][0]
    assert result.names == paper.names and result.layout == paper.layout() and seeds == [MODES_SEED]
    assert np.allclose(result.task_locations, [(p.x, p.y) for p in paper.location])
    assert result.run.plans[0].result is not None
    assert result.run.operator.name == people[0].name


def test_a_resumed_experiment_flies_the_scenario_its_store_keeps(tmp_path, monkeypatch):
    """hut experiment mission --scenario keeps the file's text in its store
    (missions/experiment.json), so --resume DIR flies the same world; a record read back has
    the file's team."""
    from hut_mj.mission import experiment
    from hut_mj.mission.executor import MissionConfig
    from hut_mj.mission.store import MissionStore

    paper = resolve("paper")
    MissionStore(tmp_path, {"experiment": "mission", "seeds": [0, 1], "router": "astar", "follower": "cacer",
                            "picture": MissionConfig().picture.to_dict(), "scenario": scenario_text(paper)})
    seen = {}

    class Flown(Exception):
        pass

    def run(seeds, **kwargs):
        seen.update(kwargs, seeds=list(seeds))
        raise Flown

    monkeypatch.setattr(experiment, "run", run)
    with pytest.raises(Flown):
        main(["experiment", "mission", "--resume", str(tmp_path), "--json"])
    assert seen["seeds"] == [0, 1] and seen["resume"] and scenario_text(seen["scenario"]) == scenario_text(paper)
    store = MissionStore(tmp_path, {"experiment": "mission", "seeds": [0, 1], "router": "astar",
                                    "follower": "cacer", "picture": MissionConfig().picture.to_dict(),
                                    "scenario": scenario_text(paper)}, resume=True)
    arrays = {name: np.zeros((1, 1)) for name in ("tracks", "alive", "units", "task_locations", "security")}
    from hut_mj.mission.store import MissionRecord

    store.save("planned", 0, MissionRecord({"lost": []}, **arrays))
    back = store.load("planned", 0, paper.layout())
    assert back.names == paper.names and back.manned == tuple(a.name for a in paper.aircraft if a.airframe == "mav")
