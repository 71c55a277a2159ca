"""Independent units of work, run one after another or fanned out as Ray tasks.

A sweep (training seeds, followers x conditions, ...) is a list of ``Unit``: a name, a
module-level function and its keyword arguments, each unit independent of the others. Without
Ray they run in order in this process, exactly as the commands always ran them; with
``RayOptions`` they run as Ray tasks, on a local Ray started for the sweep (and shut down after
it) or on a running cluster (``address="auto"`` or ``"HOST:PORT"``):

    results = run_units(units, ray=RayOptions(num_cpus=2), desc="train")   # {name: result}

The driver gathers the results as they finish (one progress bar over the whole sweep) and the
caller writes them; a worker that dies is retried (``RayOptions.retries``), a unit that raises
is reported by name in ``UnitsFailed``, which keeps the results of every unit that finished.
Each task gets ``cpus_per_unit`` cores and its thread pools are held to them (torch, OpenMP,
BLAS and MuJoCo's batch threads, through ``HUT_MJ_THREADS``), so workers do not oversubscribe
the machine. Ray is an optional dependency: ``pip install -e '.[ray]'``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from tqdm import tqdm


from hut_mj.suite.batched import THREADS_VARIABLE  # BatchedEnv (nthread=0), rl.train (threads=None)

_THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                     THREADS_VARIABLE)


class RayMissing(ValueError):
    """``--ray`` was asked for without Ray installed (a ValueError: the command line says it
    as a usage error, before any work)."""


class UnitsFailed(RuntimeError):
    """Some units of a sweep failed; ``finished`` holds the results of those that did not.

    Attributes:
        failed: unit name -> the error, as text.
        finished: unit name -> result, for every unit that finished.
    """

    def __init__(self, failed: dict[str, str], finished: dict[str, Any]):
        self.failed, self.finished = failed, finished
        names = ", ".join(failed)
        first = next(iter(failed.values()))
        super().__init__(f"{len(failed)} of {len(failed) + len(finished)} units failed ({names}); "
                         f"{len(finished)} finished and are kept. First error: {first}")


@dataclass(frozen=True)
class Unit:
    """One independent piece of a sweep: ``function(**kwargs)``, known by ``name``.

    ``function`` must be importable by its module path (a module-level function), so a Ray
    worker finds the same code."""

    name: str
    function: Callable[..., Any]
    kwargs: dict = field(default_factory=dict)


@dataclass(frozen=True)
class RayOptions:
    """Where and how to run a sweep on Ray.

    Attributes:
        address: a running cluster (``"auto"``, ``"HOST:PORT"``); None starts a local Ray for
            the sweep and shuts it down at the end.
        num_cpus: cores of the local Ray (default: all); ignored with ``address``.
        cpus_per_unit: cores each unit gets, and the size of its thread pools.
        retries: how many times a unit whose worker died runs again.
    """

    address: str | None = None
    num_cpus: int | None = None
    cpus_per_unit: int = 1
    retries: int = 2

    def __post_init__(self):
        if self.num_cpus is not None and self.num_cpus < 1:
            raise ValueError(f"--num-cpus must be >= 1, got {self.num_cpus}")
        if self.cpus_per_unit < 1:
            raise ValueError(f"cpus per unit must be >= 1, got {self.cpus_per_unit}")


def require_ray():
    """Import Ray, or say how to install it."""
    try:
        import ray
    except ImportError:
        raise RayMissing("--ray needs Ray, an optional dependency: pip install -e '.[ray]' "
                         "(or pip install 'ray[default]>=2.9'); without --ray the sweep runs "
                         "serially") from None
    return ray


def thread_environment(cpus: int) -> dict[str, str]:
    """The environment variables that hold a process's thread pools to ``cpus``."""
    return {name: str(cpus) for name in _THREAD_VARIABLES}


def _run_unit(function: Callable[..., Any], kwargs: dict, cpus: int) -> Any:
    """A unit inside a Ray worker, with its thread pools held to ``cpus``."""
    os.environ.update(thread_environment(cpus))
    try:
        import torch

        torch.set_num_threads(cpus)
    except ImportError:  # pragma: no cover - torch is a dependency
        pass
    return function(**kwargs)


def run_units(units: Sequence[Unit], ray: RayOptions | None = None, progress: bool = True,
              desc: str = "units", on_result: Callable[[str, Any], None] | None = None
              ) -> dict[str, Any]:
    """Run every unit; return {name: result} in the units' order.

    ``on_result(name, result)`` runs on the driver as each unit comes back (in the order they
    finish), so a long sweep can write each unit's output at once: an interrupted sweep then
    keeps every unit finished before it.

    Raises:
        ValueError: two units share a name.
        RayMissing: ``ray`` given and Ray not installed.
        UnitsFailed: (Ray) some units failed; the others' results are in ``finished``.
        Exception: (serial) the first unit's error, as the commands always raised it.
    """
    names = [u.name for u in units]
    if len(set(names)) != len(names):
        raise ValueError(f"unit names must be unique: {names}")
    if ray is None:
        results = {}
        for unit in tqdm(units, desc=desc, disable=not progress):
            results[unit.name] = unit.function(**unit.kwargs)
            if on_result is not None:
                on_result(unit.name, results[unit.name])
        return results
    return _run_on_ray(units, ray, progress, desc, on_result)


def _run_on_ray(units: Sequence[Unit], options: RayOptions, progress: bool, desc: str, on_result):
    ray = require_ray()
    started = not ray.is_initialized()
    if started:
        init = dict(include_dashboard=False, log_to_driver=False,
                    runtime_env={"env_vars": thread_environment(options.cpus_per_unit)})
        if options.address is not None:
            ray.init(address=options.address, **init)
        else:
            ray.init(num_cpus=options.num_cpus, **init)
    try:
        task = ray.remote(num_cpus=options.cpus_per_unit, max_retries=options.retries,
                          retry_exceptions=False)(_run_unit)
        pending = {task.remote(u.function, u.kwargs, options.cpus_per_unit): u.name for u in units}
        results, failed = {}, {}
        with tqdm(total=len(units), desc=f"{desc} (ray)", disable=not progress) as bar:
            waiting = list(pending)
            while waiting:
                done, waiting = ray.wait(waiting, num_returns=1)
                for ref in done:
                    name = pending[ref]
                    try:
                        results[name] = ray.get(ref)
                    except ray.exceptions.RayTaskError as error:
                        cause = error.cause if getattr(error, "cause", None) is not None else error
                        failed[name] = f"{type(cause).__name__}: {cause}"
                    except ray.exceptions.RayError as error:  # the worker died past its retries
                        failed[name] = f"{type(error).__name__}: {error}"
                    else:
                        if on_result is not None:
                            on_result(name, results[name])
                    bar.update(1)
    finally:
        if started:
            ray.shutdown()
    finished = {u.name: results[u.name] for u in units if u.name in results}
    if failed:
        raise UnitsFailed({u.name: failed[u.name] for u in units if u.name in failed}, finished)
    return finished
