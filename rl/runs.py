"""A training run's directory: configuration, seed and versions, the CSV and TensorBoard logs,
and the checkpoints.

    RUN/config.json        algorithm, task, seed, every hyperparameter, package versions
    RUN/progress.csv       one row per ``log_every`` episodes (rewritten atomically)
    RUN/tensorboard/       the same scalars for ``tensorboard --logdir RUN``
    RUN/checkpoint.pt      the latest training checkpoint (atomic; resume from it)
    RUN/policy.pt          the acting network alone, float16 (what ``rl.policies`` ships): the
                           last one, or for D3QN the candidate best on validation scenarios
                           (a checkpoint's network or the mean of several)
"""

from __future__ import annotations

import csv
import dataclasses
import io
import platform
from importlib import metadata
from pathlib import Path

import numpy as np
import torch

from hut_mj.outputs import write_atomic, write_json
from rl import checkpoint as ckpt


def versions() -> dict[str, str]:
    import mujoco

    out = dict(python=platform.python_version(), mujoco=mujoco.__version__,
               numpy=np.__version__, torch=str(torch.__version__))
    for package in ("hut-mj", "dm-control"):
        try:
            out[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            out[package] = "not installed"
    return out


def config_dict(config) -> dict:
    return {k: list(v) if isinstance(v, tuple) else v
            for k, v in dataclasses.asdict(config).items()}


def config_from_dict(cls, values: dict):
    """Rebuild a config dataclass, rejecting unknown keys by name."""
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(values) - set(names)
    if unknown:
        raise ckpt.CheckpointError(f"configuration has keys {sorted(unknown)} that "
                                   f"{cls.__name__} does not know (written by another version?)")
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


class Run:
    """Logs and checkpoints of one training run in ``directory``."""

    def __init__(self, directory, algo: str, config, tensorboard: bool = True):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.algo = algo
        self.config = config
        self.rows: list[dict] = []
        csv_path = self.directory / "progress.csv"
        if csv_path.exists():  # resuming: keep the rows already logged
            with open(csv_path, newline="") as f:
                self.rows = [{k: float(v) for k, v in row.items() if v != ""}
                             for row in csv.DictReader(f)]
        write_json(self.directory / "config.json",
                   dict(algo=algo, config=config_dict(config), seed=config.seed,
                        versions=versions()))
        self.writer = None
        if tensorboard:
            from torch.utils.tensorboard import SummaryWriter

            self.writer = SummaryWriter(str(self.directory / "tensorboard"))

    @property
    def checkpoint_path(self) -> Path:
        return self.directory / "checkpoint.pt"

    @property
    def policy_path(self) -> Path:
        return self.directory / "policy.pt"

    def log(self, row: dict) -> None:
        """Append a row (episode, decisions, ... scalars) to the CSV and TensorBoard; a row
        at the episode of the last one adds its columns to it, and rows past ``episode`` (left
        by the run a resume started from) are dropped."""
        merged = {}
        for r in self.rows:
            if r["episode"] == row["episode"]:
                merged.update(r)
        self.rows = [r for r in self.rows if r["episode"] < row["episode"]] + [{**merged, **row}]
        # every column any row has, in order of appearance (validation rows add columns)
        columns = list(dict.fromkeys(k for r in self.rows for k in r))
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=columns)
        writer.writeheader()
        for r in self.rows:
            writer.writerow({k: r.get(k, "") for k in columns})
        write_atomic(self.directory / "progress.csv", buffer.getvalue())
        if self.writer is not None:
            for key, value in row.items():
                if key != "episode":
                    self.writer.add_scalar(key, value, int(row["episode"]))
            self.writer.flush()

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()


def rng_state(random: np.random.Generator) -> dict:
    return dict(torch=torch.get_rng_state(), numpy=random.bit_generator.state)


def restore_rng(state: dict, random: np.random.Generator) -> None:
    if "torch" in state:
        torch.set_rng_state(state["torch"])
    if "numpy" in state:
        random.bit_generator.state = state["numpy"]


def save_agent(path, agent, config, spaces: dict, progress: dict, random=None,
               policy_only: bool = False, acting: str = "actor",
               network: str | None = None) -> Path:
    """Checkpoint ``agent`` (a training checkpoint, or only its ``acting`` network: by
    default the module of that name, else the module ``network`` stored under that name)."""
    modules = {name: m.state_dict() for name, m in agent.modules().items()}
    if policy_only:
        modules = {acting: modules[network or acting]}
    return ckpt.save(path, ckpt.Checkpoint(
        algo=agent.algo, config=config_dict(config), spaces=spaces, modules=modules,
        optimizers={} if policy_only else {n: o.state_dict()
                                           for n, o in agent.optimizers().items()},
        progress=progress, rng={} if policy_only or random is None else rng_state(random),
        versions=versions(), kind="policy" if policy_only else "training"), half=policy_only)


def restore_agent(agent, checkpoint: ckpt.Checkpoint, path) -> None:
    """Load a training checkpoint's networks and optimisers into ``agent``."""
    if checkpoint.kind != "training":
        raise ckpt.CheckpointError(f"{path} is a shipped policy (acting network only); resume "
                                   "needs a run's checkpoint.pt, or retrain with --reproduce")
    for name, module in agent.modules().items():
        if name not in checkpoint.modules:
            raise ckpt.CheckpointError(f"{path} lacks network {name!r}")
        ckpt.load_module(module, checkpoint.modules[name], name, path)
    for name, optimizer in agent.optimizers().items():
        optimizer.load_state_dict(checkpoint.optimizers[name])
