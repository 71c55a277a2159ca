"""scripts/initiative.py's assembly of its cells (no missions flown: the rows are given)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import initiative  # noqa: E402


def _rows(successes, times=None):
    times = times or [300.0] * len(successes)
    return [{"seed": 5000 + i, "success": bool(s), "mission_time": t, "missiles_fired": 4, "lost": [], "end": "x"}
            for i, (s, t) in enumerate(zip(successes, times))]


def test_a_cell_pairs_its_missions_with_the_others_seed_by_seed():
    cell = initiative._cell(_rows([1, 1, 0, 1], [300, 320, 600, 340]), {"autonomous": _rows([1, 0, 0, 1], [310, 600, 600, 330])})
    assert cell["successes"] == 3 and cell["missions"] == 4
    assert cell["success - autonomous"]["mean"] == pytest.approx(0.25)
    assert cell["time - autonomous (both successful)"]["n"] == 2
    assert cell["time - autonomous (both successful)"]["mean"] == pytest.approx(0.0)
    with pytest.raises(AssertionError, match="not paired"):
        initiative._cell(_rows([1, 1]), {"autonomous": _rows([1])[:1] + [dict(_rows([1])[0], seed=9)]})


def test_the_sweep_pairs_each_cell_with_autonomy_at_its_own_picture_errors():
    jobs = initiative.sweep_jobs(2, 1, False)
    assert len(jobs) == len(initiative.ERROR_SCALES) * (1 + len(initiative.COVERAGES)) + len(initiative.VETO_WINDOWS)
    rows = {}
    for name in jobs:
        mode = "autonomous" if "autonomous" in name else "mixed"
        rows[name] = {mode: _rows([1, 0] if mode == "mixed" else [0, 0])}
    sweep = initiative.sweep(rows, 2, 1)
    assert len(sweep["grid"]) == 9 and len(sweep["veto_windows"]) == 4
    assert all(c["success - autonomous"]["mean"] == pytest.approx(0.5) for c in sweep["grid"])


def test_unknown_parts_and_bad_counts_are_refused_before_any_mission(tmp_path, capsys):
    with pytest.raises(SystemExit) as raised:
        initiative.main(["--out", str(tmp_path), "--parts", "sweeps"])
    assert raised.value.code == 2 and "choose from ablations, sweep, sizes" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        initiative.main(["--out", str(tmp_path), "--jobs", "0"])
    assert "--jobs must be >= 1" in capsys.readouterr().err


def test_the_team_sizes_pair_mixed_with_autonomy_flown_by_the_same_team():
    jobs = initiative.size_jobs(2, 1, False)
    assert sorted(job[6] for job in jobs.values()) == sorted(2 * list(initiative.FORMATIONS))
    rows = {}
    for name in jobs:
        mode = "autonomous" if "autonomous" in name else "mixed"
        rows[name] = {mode: _rows([1, 1] if mode == "mixed" else [1, 0])}
    sizes = initiative.sizes(rows, 2, 1)
    assert [c["uavs"] for c in sizes["cells"]] == [2 * f for f in initiative.FORMATIONS]
    assert all(c["success - autonomous"]["mean"] == pytest.approx(0.5) for c in sizes["cells"])
    assert all(c["autonomous"]["successes"] == 1 for c in sizes["cells"])


def test_the_cell_logs_refuse_a_cell_outside_the_sweeps_ranges_before_flying(capsys):
    import initiative_logs

    for argv in (["--coverage", "1.5", "--errors", "1"], ["--coverage", "0.4", "--errors", "-1"],
                 ["--coverage", "0", "--errors", "2", "--operators", "0"]):
        with pytest.raises(SystemExit) as raised:
            initiative_logs.main(argv)
        assert raised.value.code == 2
    assert "--coverage must be in [0, 1]" in capsys.readouterr().err
