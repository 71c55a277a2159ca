"""``hut plan`` and ``hut bench planner`` entry points (on the mission suite's scenarios)."""

from __future__ import annotations

import json

import pytest

from hut_mj.mission.plan_cli import bench_main, plan_main


def test_plan_writes_every_output(tmp_path, capsys):
    out = tmp_path / "plan"
    assert plan_main(["--seed", "0", "--out", str(out), "--max-nodes", "3000", "--k", "2"]) == 0
    printed = capsys.readouterr().out
    assert "Cost breakdown (best plan)" in printed
    for name in ("plan_tree.dot", "action_streams.png", "summary.txt", "plan.json", "ia_table.html"):
        assert (out / name).is_file(), name
    data = json.loads((out / "plan.json").read_text())
    assert data["search"]["nodes_expanded"] <= 3000
    assert data["problem"] == "hut-5"


def test_plan_replans_after_events(tmp_path, capsys):
    out = tmp_path / "events"
    code = plan_main(["--out", str(out), "--quiet", "--max-nodes", "3000", "--lose", "UAVzd1",
                      "--comm-fail", "UAVz2", "--at", "120"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "replan_summary: " in printed
    summary = (out / "replan_summary.txt").read_text()
    assert "replanned at t=120 after: aircraft UAVzd1 lost; communication failure on UAVz2" in summary
    data = json.loads((out / "replan_plan.json").read_text())
    executed = [a for a in data["plans"][0]["actions"] if a["executed"]]
    assert executed and all(a["start"] < 120 for a in executed)


def test_plan_reports_errors_and_usage(tmp_path, capsys):
    assert plan_main(["--aircraft", "7", "--out", str(tmp_path)]) == 1
    assert "multiple of 5" in capsys.readouterr().err
    assert plan_main(["--lose", "UAVx1", "--out", str(tmp_path), "--max-nodes", "500"]) == 1
    assert "unknown aircraft 'UAVx1'" in capsys.readouterr().err
    assert plan_main(["--weight", "wasted", "--out", str(tmp_path)]) == 2
    for bad in ("nan", "-5", "inf"):
        assert plan_main(["--at", bad, "--out", str(tmp_path)]) == 2
        assert "--at must be a finite time >= 0 s" in capsys.readouterr().err
    assert plan_main(["--help"]) == 0
    assert "usage: hut plan" in capsys.readouterr().out


def test_bench_json_report(capsys):
    pytest.importorskip("gtpyhop")
    capsys.readouterr()  # gtpyhop prints a banner when first imported
    assert bench_main(["--sizes", "5", "10", "--repeats", "1", "--max-nodes", "300", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [row["aircraft"] for row in report["sizes"]] == [5, 10]
    for row in report["sizes"]:
        # the bound stops the optimisation; without a plan by then the first plan is returned
        assert row["ours"]["nodes"] <= 300 + row["ours_first_plan"]["nodes"]
        assert row["ours"]["fallback_first_plan"] == (row["ours"]["nodes"] > 300)
        assert row["gtpyhop"]["nodes"] == row["ours_first_plan"]["nodes"]
        assert row["same_plan_as_gtpyhop"] is True
        assert row["ratio"] == pytest.approx(row["ours"]["seconds"] / row["gtpyhop"]["seconds"])
        assert row["ratio_same_search"] > 0
    assert set(report["goals"]) == {"ratio_same_search_le_1", "ratio_full_le_1", "five_aircraft_under_1s"}


def test_bench_table_and_file(tmp_path, capsys):
    pytest.importorskip("gtpyhop")
    out = tmp_path / "bench.json"
    assert bench_main(["--sizes", "5", "--repeats", "1", "--max-nodes", "200", "--out", str(out)]) == 0
    table = capsys.readouterr().out
    assert "GTPyhop ms" in table and "goals:" in table
    assert json.loads(out.read_text())["sizes"][0]["aircraft"] == 5
    assert bench_main(["--repeats", "0"]) == 2


def test_bench_quick_and_refused_weights(capsys):
    pytest.importorskip("gtpyhop")
    capsys.readouterr()
    assert bench_main(["--quick", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [row["aircraft"] for row in report["sizes"]] == [5] and report["repeats"] == 1
    for weight in ("wasted_time=-1", "wasted_time=inf", "wasted_time=nan"):
        assert plan_main(["--weight", weight]) == 2
        assert "a social rule's weight is a finite number >= 0" in capsys.readouterr().err
