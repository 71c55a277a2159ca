"""The one-way layering of docs/architecture.md, as the import-linter contracts of
pyproject.toml state it: physics < control < suites < learning < applications, the package
root hut_mj in physics, and planner free of the simulator.

    test_contracts_are_kept                  ``lint-imports`` on the project: every contract kept
    test_every_module_of_hut_mj_is_layered   no module of hut_mj escapes the layers contract
    test_an_upward_import_breaks_a_contract  the contracts catch an upward import, a deferred one
                                             (inside a function) included, in a copy of the tree
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

pytest.importorskip("importlinter", reason="import-linter is in the dev extra: pip install -e .[dev]")

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("hut_mj", "control", "rl", "planner")
#: lint-imports from this interpreter's import-linter, whatever PATH holds
LINT = [sys.executable, "-c", "from importlinter.cli import lint_imports_command; "
        "lint_imports_command()", "--no-cache"]


def config() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]


def lint(cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(cwd), NO_COLOR="1", COLUMNS="200")
    return subprocess.run(LINT, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def broken(result: subprocess.CompletedProcess) -> list[str]:
    """The names of the contracts a lint-imports run reports broken."""
    return re.findall(r"^(.+?) BROKEN\s*$", result.stdout, re.M)


def failure(result: subprocess.CompletedProcess) -> str:
    """What to print when contracts break: their names, then import-linter's own account."""
    names = broken(result)
    detail = result.stdout[result.stdout.find("Broken contracts"):] if names else result.stdout
    return (f"import-linter contract(s) broken: {', '.join(names) or '(none reported)'} "
            f"(rc {result.returncode}); see docs/architecture.md for the rule\n{detail}\n"
            f"{result.stderr}")


def test_contracts_are_kept():
    result = lint(ROOT)
    assert result.returncode == 0 and not broken(result), failure(result)
    assert re.search(r"Contracts: \d+ kept, 0 broken", result.stdout), result.stdout


def _layer_modules() -> set[str]:
    layers = next(c for c in config()["contracts"] if c["type"] == "layers")["layers"]
    return {name.strip().strip("()") for layer in layers for name in re.split(r"[|:]", layer)}


def test_every_module_of_hut_mj_is_layered():
    """A new module of hut_mj must be put in a layer (pyproject.toml's layers contract), or
    nothing would check what it imports."""
    listed = _layer_modules()
    found = {f"hut_mj.{p.stem}" for p in (ROOT / "hut_mj").glob("*.py") if p.stem != "__init__"}
    found |= {f"hut_mj.{p.parent.name}" for p in (ROOT / "hut_mj").glob("*/__init__.py")}
    missing = sorted(found - listed)
    assert not missing, (f"{', '.join(missing)} in no layer of pyproject.toml's "
                         "[tool.importlinter] layers contract (docs/architecture.md)")
    for package in ("control", "rl"):
        assert package in listed
    # the root module and planner have contracts of their own
    ids = {c.get("id") for c in config()["contracts"]}
    assert {"layers", "physics-root", "planner"} <= ids


@pytest.fixture(scope="module")
def tree(tmp_path_factory) -> Path:
    """A copy of the packages' Python sources and of pyproject.toml, to break on purpose."""
    root = tmp_path_factory.mktemp("tree")
    for package in PACKAGES:
        for source in (ROOT / package).rglob("*.py"):
            if "__pycache__" in source.parts:
                continue
            target = root / source.relative_to(ROOT)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, target)
    shutil.copyfile(ROOT / "pyproject.toml", root / "pyproject.toml")
    return root


@pytest.mark.parametrize("module, line, contract", [
    # a controller reading a suite (deferred, inside a function: it counts too)
    ("control/registry.py", "def _probe():\n    from hut_mj.suite import flocking  # noqa\n",
     "physics < control < suites < learning < applications"),
    # a suite importing an application
    ("hut_mj/suite/threats.py", "from hut_mj import viewer  # noqa\n",
     "physics < control < suites < learning < applications"),
    # physics importing the learning layer
    ("hut_mj/situation.py", "import rl.providers  # noqa\n",
     "physics < control < suites < learning < applications"),
    # the package root importing a suite
    ("hut_mj/__init__.py", "from hut_mj import suite  # noqa\n",
     "the package root hut_mj (hut_mj/__init__.py) is physics"),
    # the planner importing the simulator
    ("planner/plan.py", "import control.registry  # noqa\n",
     "planner imports nothing of the simulator"),
])
def test_an_upward_import_breaks_a_contract(tree, module, line, contract):
    path = tree / module
    original = path.read_text()
    try:
        path.write_text(original + "\n\n" + line)
        result = lint(tree)
    finally:
        path.write_text(original)
    assert result.returncode != 0, result.stdout
    assert contract in broken(result), failure(result)  # (the root's import breaks the layers
    # contract too: control -> hut_mj -> hut_mj.suite is an upward chain)
