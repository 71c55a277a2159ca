"""The hut command line, end to end (short runs)."""

import json
import subprocess
import sys

import pytest

from hut_mj import bench, cli


def test_demo_prints_the_table_and_writes_plot_and_json(tmp_path, capsys):
    plot, figures = tmp_path / "flight.png", tmp_path / "figures.json"
    assert cli.main(["demo", "--duration", "5", "--plot", str(plot), "--json", str(figures)]) == 0
    out = capsys.readouterr().out
    for name in ("mav", "uav_z", "uav_zd"):
        assert name in out
    assert plot.stat().st_size > 20_000  # a real figure, not an empty canvas
    rows = json.loads(figures.read_text())
    assert [r["airframe"] for r in rows] == ["mav", "uav_z", "uav_zd"]
    for r in rows:
        assert abs(r["turn"]["error_percent"]) < 3 and abs(r["glide"]["error_percent"]) < 5


def test_bench_physics_reports_every_case_and_the_ratio(capsys):
    result = bench.physics(nsim=8, repeats=1, quick=True, progress=False)
    assert {(c["scene"], c["mode"], c["aero"]) for c in result["cases"]} == {
        (s, m, a) for s in ("uav_z", "team") for m in ("single", "batch") for a in (True, False)}
    assert all(c["steps_per_second"] > 0 for c in result["cases"])
    assert set(result["ratios"]) == {"uav_z/single", "uav_z/batch", "team/single", "team/batch"}
    assert "with/without plugin" in bench.format_physics(result)


def test_console_script_runs_bench_json():
    out = subprocess.run([sys.executable, "-m", "hut_mj.cli", "bench", "physics", "--json",
                          "--quick", "--repeats", "1", "--nsim", "4"],
                         capture_output=True, text=True, check=True).stdout
    assert json.loads(out)["benchmark"] == "physics"


def test_unknown_command_is_a_usage_error():
    with pytest.raises(SystemExit) as e:
        cli.main(["fly-to-the-moon"])
    assert e.value.code == 2
