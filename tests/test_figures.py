"""The figures and tables of README.md and docs/ are what their commands last gave.

Every table quoted from a command sits between ``<!-- figure: NAME/BLOCK -->`` markers and is
written by ``scripts/figures.py`` from ``docs/data/NAME.json``, the JSON that command wrote (the
benchmarks: the one JSON of ``scripts/bench_all.py``). These tests fail when someone edits a
number by hand, or reruns a command without rewriting the blocks.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up while the class is built
    spec.loader.exec_module(module)
    return module


figures = _load("figures")
bench_all = _load("bench_all")


def test_every_block_is_what_its_stored_json_renders_to():
    assert figures.render(check=True) == [], (
        "a block of README.md or docs/ differs from docs/data; run `python scripts/figures.py --render` "
        "(or rerun the figure's command: `python scripts/figures.py NAME`)")


def test_the_readme_quotes_the_benchmarks_and_the_experiments_through_blocks():
    readme = (ROOT / "README.md").read_text()
    named = {(m["name"], m["block"]) for m in figures.blocks_in(readme)}
    assert {("bench", "physics"), ("bench", "others"), ("console-pace", "readme")} <= named


@pytest.mark.parametrize("name", sorted({m["name"] for p in figures.DOCUMENTS
                                         for m in figures.blocks_in(p.read_text())}))
def test_stored_data_says_how_it_was_made(name):
    data = figures.stored(name)
    assert data is not None, f"no docs/data/{name}.json; run `python scripts/figures.py {name}`"
    assert data["figure"] == name and data["wall_s"] > 0 and data["command"]
    assert set(data["machine"]) >= {"cpus", "mujoco"}
    if name == "bench":  # the quoted benchmarks are full runs, every benchmark side by side
        assert data["result"]["quick"] is False
        assert set(data["result"]["benchmarks"]) == set(bench_all.BENCHMARKS)
        machines = [b["result"].get("machine") for b in data["result"]["benchmarks"].values()]
        versions = {m.get("mujoco") for m in machines if isinstance(m, dict)}
        assert versions - {None} == {data["result"]["machine"]["mujoco"]} == {data["machine"]["mujoco"]}


def test_a_hand_edited_number_is_caught():
    readme = ROOT / "README.md"
    text = readme.read_text()
    block = next(m for m in figures.blocks_in(text) if m["name"] == "bench")
    edited = text[:block.start("body")] + text[block.start("body"):block.end("body")].replace(
        "|", "| 9", 1) + text[block.end("body"):]
    assert figures.render_document(edited, readme) == text


def test_an_unknown_block_is_refused_naming_the_registered_ones():
    text = "<!-- figure: bench/nonsense -->\nold\n<!-- /figure -->\n"
    with pytest.raises(KeyError, match=r"README.md: unknown block bench/nonsense; registered: bench/physics"):
        figures.render_document(text, ROOT / "README.md")


def test_command_line_refusals():
    run = lambda *a: subprocess.run([sys.executable, *a], cwd=ROOT, capture_output=True, text=True)  # noqa: E731
    done = run("scripts/figures.py", "nonsense")
    assert done.returncode == 2 and "unknown figure(s) nonsense; choose from bench" in done.stderr
    done = run("scripts/bench_all.py", "--only", "physics,warp")
    assert done.returncode == 2 and "unknown benchmark(s) ['warp']; choose from physics" in done.stderr
    done = run("scripts/bench_all.py", "--out", "/nonexistent/bench.json")
    assert done.returncode == 2 and "/nonexistent does not exist" in done.stderr
    listing = run("scripts/figures.py", "--list")
    assert listing.returncode == 0
    assert all(name in listing.stdout for name in figures.REGISTRY)


def test_bench_json_round_trips_through_the_renderers():
    data = figures.stored("bench")
    assert data is not None
    text = json.dumps(data)
    for block, renderer in figures.REGISTRY["bench"].blocks.items():
        assert renderer(json.loads(text)).endswith("\n"), block
