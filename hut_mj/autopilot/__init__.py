"""The ``hut.autopilot`` engine plugin: gains as data, the instance in the model, and the loop.

The cascaded autopilot of every aircraft runs in C inside ``mj_step`` (``hut_autopilot.c``, built
with ``hut.aero`` by ``hut_mj.aero.build``), at its own control rate, so a whole decision of a
suite is one ``mj_step(model, data, nstep)`` or one ``Batch.step(nstep=...)``.

Gains. ``control.gains`` designs them (successive loop closure) and ``hut gains --write`` writes
one file per airframe, ``models/autopilot/<airframe>.json``; ``load_gains`` reads and checks a
file, and ``hut_mj.load_airframe(..., autopilot=True)`` / ``build_scene(..., autopilot=True)``
put them in the model as the instance's config. The physics needs nothing from ``control`` at
run time.

State. Each instance holds ``STATE_FIELDS`` in ``plugin_state``: the setpoints (the inputs), the
integrators, the phase in the control period, the held commands, a queued setpoint change and
the engaged flag. Plugin state rather than ``act`` or user data: MuJoCo's state functions
(``mj_getState`` with ``mjSTATE_PLUGIN``, part of ``mjSTATE_PHYSICS``), dm_control's
``physics.get_state()`` and ``mujoco.batch.Batch``'s state rows all carry it, it is per
instance (so attaching airframes keeps each aircraft's own), and it adds no actuators or user
slots to the model. ``ClosedLoop`` reads and writes it from Python.
"""

from __future__ import annotations

import functools
import json
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from hut_mj.aero.build import AUTOPILOT_PLUGIN_NAME as PLUGIN_NAME
from hut_mj.airframes import AIRFRAMES, Aircraft, aircraft_in
from hut_mj.measure import Measurement, StateIndex

#: the instance's name inside an airframe (``UAVz1/autopilot`` once attached with a prefix)
INSTANCE_NAME = "autopilot"
#: scalar entries of a gains file, as the plugin's config keys
SCALAR_KEYS = ("roll_kp", "roll_kd", "roll_ki", "pitch_kp", "pitch_kd", "altitude_kp",
               "altitude_ki", "altitude_kd", "speed_kp", "speed_ki", "sideslip_kp", "sideslip_ki",
               "yaw_damper", "stall_speed", "alpha_limit", "cruise_speed", "max_bank",
               "max_pitch", "min_altitude", "max_altitude", "speed_min", "speed_max")
#: the level-trim schedules over the speed band (the feedforward), equal lengths
SCHEDULE_KEYS = ("schedule_speed", "schedule_pitch", "schedule_throttle", "schedule_elevator")
#: the plugin's config attributes in its declaration order (hut_autopilot.c's kAttributes)
ATTRIBUTES = SCALAR_KEYS + ("rate_hz", "initial_altitude") + SCHEDULE_KEYS + ("body", "airframe")
#: plugin_state of one instance, in order (hut_autopilot.c's S_* enum)
STATE_FIELDS = ("roll_setpoint", "speed_setpoint", "altitude_setpoint", "roll_integrator",
                "altitude_integrator", "speed_integrator", "sideslip_integrator", "phase",
                "aileron", "elevator", "rudder", "throttle", "queue", "queue_roll",
                "queue_speed", "queue_altitude", "engaged")
_F = {name: i for i, name in enumerate(STATE_FIELDS)}
DEFAULT_RATE_HZ = 50.0
#: the altitude setpoint after a reset (m)
INITIAL_ALTITUDE = 500.0


class GainsFileError(ValueError):
    """A gains file is missing, unreadable, incomplete, non-finite or for another airframe."""


class SetpointClippedWarning(UserWarning):
    """A setpoint outside its airframe's envelope was clipped (said once per kind and autopilot)."""


@dataclass(frozen=True)
class SetpointReport:
    """Which setpoints of the last ``command`` were clipped to the limits, (N,) masks."""

    roll: np.ndarray
    speed: np.ndarray
    altitude: np.ndarray

    @property
    def any(self) -> bool:
        return bool(self.roll.any() or self.speed.any() or self.altitude.any())


# ---------------------------------------------------------------------- gains files


def gains_path(airframe: str) -> Path:
    """Where the gains file of ``airframe`` lives (``models/autopilot/<airframe>.json``)."""
    if airframe not in AIRFRAMES:
        raise ValueError(f"unknown airframe {airframe!r}; choose one of {', '.join(AIRFRAMES)}")
    return Path(str(resources.files("hut_mj.models").joinpath("autopilot", f"{airframe}.json")))


def check_gains(record: dict, airframe: str, source: str) -> dict:
    """Check a gains record (the parsed file) and return {key: float or tuple of floats}.

    Raises:
        GainsFileError: naming ``source``, the key and the fix.
    """
    fix = "regenerate it with `hut gains --write`"
    if not isinstance(record, dict):
        raise GainsFileError(f"{source}: a gains file holds one JSON object; {fix}")
    if record.get("airframe") != airframe:
        raise GainsFileError(f"{source} holds gains for airframe {record.get('airframe')!r}, "
                             f"not {airframe!r}: use models/autopilot/{airframe}.json, or {fix}")
    out: dict = {}
    for key in SCALAR_KEYS:
        value = record.get(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise GainsFileError(f"{source}: key {key!r} is {'missing' if value is None else repr(value)}"
                                 f", not a number; {fix}")
        if not math.isfinite(value):
            raise GainsFileError(f"{source}: key {key!r} is not finite ({value}); {fix}")
        out[key] = float(value)
    lengths = set()
    for key in SCHEDULE_KEYS:
        values = record.get(key)
        if (not isinstance(values, list) or len(values) < 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)):
            raise GainsFileError(f"{source}: key {key!r} must be a list of at least 2 numbers; {fix}")
        if not all(math.isfinite(v) for v in values):
            raise GainsFileError(f"{source}: key {key!r} holds a non-finite entry; {fix}")
        lengths.add(len(values))
        out[key] = tuple(float(v) for v in values)
    if len(lengths) != 1:
        raise GainsFileError(f"{source}: the schedules have different lengths {sorted(lengths)}; {fix}")
    if not all(b > a for a, b in zip(out["schedule_speed"], out["schedule_speed"][1:])):
        raise GainsFileError(f"{source}: 'schedule_speed' must increase strictly; {fix}")
    return out


@functools.lru_cache(maxsize=None)
def _load_cached(airframe: str, path: str, stamp: float) -> dict:
    source = Path(path)
    try:
        record = json.loads(source.read_text())
    except FileNotFoundError:
        raise GainsFileError(f"no autopilot gains file {source} for airframe {airframe!r}: "
                             "write it with `hut gains --write`") from None
    except (OSError, json.JSONDecodeError) as error:
        raise GainsFileError(f"cannot read the gains file {source} ({error}); regenerate it "
                             "with `hut gains --write`") from None
    return check_gains(record, airframe, str(source))


def load_gains(airframe: str, path: str | Path | None = None) -> dict:
    """The checked gains of ``airframe`` from its file (or ``path``): {key: value}.

    Raises:
        ValueError: unknown airframe.
        GainsFileError: missing, unreadable, incomplete, non-finite or another airframe's file.
    """
    source = Path(path) if path is not None else gains_path(airframe)
    try:
        stamp = source.stat().st_mtime_ns
    except OSError:
        stamp = -1
    return _load_cached(airframe, str(source), stamp)


def config(gains: dict, airframe: str, rate_hz: float = DEFAULT_RATE_HZ) -> dict[str, str]:
    """The plugin instance's config strings (``repr`` of each float: exact round trips)."""
    out = {key: repr(gains[key]) for key in SCALAR_KEYS}
    out.update({key: " ".join(repr(v) for v in gains[key]) for key in SCHEDULE_KEYS})
    out.update(body=airframe, airframe=airframe, rate_hz=repr(float(rate_hz)),
               initial_altitude=repr(INITIAL_ALTITUDE))
    return out


def add_instance(spec: mujoco.MjSpec, airframe: str, prefix: str = "",
                 rate_hz: float = DEFAULT_RATE_HZ, gains_file: str | Path | None = None) -> None:
    """Add the ``hut.autopilot`` instance flying the aircraft ``<prefix><airframe>`` of a spec,
    configured from the airframe's gains file (or ``gains_file``).

    An instance that no element references does not survive ``MjSpec.attach``, so a scene adds
    each aircraft's instance itself, named ``<prefix>autopilot``: the plugin finds its body and
    actuators in the namespace of that name."""
    if not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"autopilot rate_hz must be a positive number, got {rate_hz!r}")
    spec.activate_plugin(PLUGIN_NAME)
    plugin = spec.add_plugin(name=f"{prefix}{INSTANCE_NAME}", plugin_name=PLUGIN_NAME, active=True)
    plugin.config = config(load_gains(airframe, gains_file), airframe, rate_hz)


def instance_of(model: mujoco.MjModel, aircraft: Aircraft) -> int:
    """The plugin instance flying ``aircraft``, or -1 when the model has none."""
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PLUGIN, f"{aircraft.prefix}{INSTANCE_NAME}")


def model_config(model: mujoco.MjModel, instance: int) -> dict[str, str]:
    """The config an autopilot instance was compiled with, read back from the model (its
    attributes, NUL-separated in ``plugin_attr`` in declaration order)."""
    start = model.plugin_attradr[instance]
    end = model.plugin_attradr[instance + 1] if instance + 1 < model.nplugin else model.npluginattr
    values = bytes(model.plugin_attr[start:end]).split(b"\0")
    return {key: value.decode() for key, value in zip(ATTRIBUTES, values)}


# ---------------------------------------------------------------------- setpoints


class SetpointLimits:
    """Each controller's envelope (max bank, speed band, altitude band) and the clip-and-say
    logic both autopilots (the plugin's loop and the NumPy reference) apply to setpoints."""

    def __init__(self, airframes: Sequence[str], gains: Sequence[dict]):
        self.airframes = list(airframes)
        self.n = len(self.airframes)
        field = lambda key: np.array([g[key] for g in gains], float)  # noqa: E731
        self.max_bank = field("max_bank")
        self.speed_low, self.speed_high = field("speed_min"), field("speed_max")
        self.alt_low, self.alt_high = field("min_altitude"), field("max_altitude")
        self._low = np.stack([-self.max_bank, self.speed_low, self.alt_low])
        self._high = np.stack([self.max_bank, self.speed_high, self.alt_high])
        self.clipped_total = 0
        self._warned: set[str] = set()

    def stack(self, roll, speed, altitude, shape: tuple[int, ...] | None = None) -> np.ndarray:
        """(3, N) setpoints from scalars or arrays broadcast to ``shape`` (default (N,))."""
        stacked = np.empty((3, self.n))
        view = stacked.reshape((3, *shape)) if shape is not None else stacked
        view[0], view[1], view[2] = roll, speed, altitude
        return stacked

    def apply(self, stacked: np.ndarray, stacklevel: int = 3):
        """(3, N) setpoints (roll, speed, altitude; ``stack``) clipped to the limits, and the
        report of which were clipped.

        The first clip of each kind is said once, as a ``SetpointClippedWarning`` naming the
        aircraft, the value asked and the limit applied; later clips are counted in
        ``clipped_total``.

        Raises:
            ValueError: a non-finite setpoint (the message names the aircraft index).
        """
        names = ("roll", "speed", "altitude")
        if not np.isfinite(stacked).all():
            kind, _ = np.argwhere(~np.isfinite(stacked))[0]
            bad = np.flatnonzero(~np.isfinite(stacked[kind]))
            raise ValueError(
                f"non-finite {names[kind]} setpoint for aircraft {bad.tolist()} "
                f"({[self.airframes[i] for i in bad]}): {stacked[kind][bad].tolist()}; "
                "setpoints must be finite numbers")
        clipped = np.minimum(np.maximum(stacked, self._low), self._high)
        changed = clipped != stacked
        report = SetpointReport(roll=changed[0], speed=changed[1], altitude=changed[2])
        if changed.any():
            self.clipped_total += int(changed.sum())
            for kind, (name, unit) in enumerate(zip(names, ("rad", "m/s", "m"))):
                mask = changed[kind]
                if mask.any() and name not in self._warned:
                    self._warned.add(name)
                    i = int(np.flatnonzero(mask)[0])
                    warnings.warn(
                        f"{name} setpoint {stacked[kind, i]:.6g} {unit} of aircraft {i} "
                        f"({self.airframes[i]}) is outside its envelope and was clipped to "
                        f"{clipped[kind, i]:.6g} {unit}"
                        f"{f' ({int(mask.sum())} aircraft this call)' if mask.sum() > 1 else ''}; "
                        f"said once per autopilot, later clips are counted in clipped_total",
                        SetpointClippedWarning, stacklevel=stacklevel)
        return clipped, report


# ---------------------------------------------------------------------- the loop


class ClosedLoop:
    """Every aircraft of a model flown by its ``hut.autopilot`` instance: one MjData, or a Batch.

    ``step(periods)`` advances ``periods`` control periods in one ``mj_step`` (or one
    ``Batch.step``) call; setpoints go in, and integrators, commands and the phase stay in
    ``plugin_state``.

    Args:
        model: a model built with ``autopilot=True`` (``hut_mj.load_airframe``,
            ``hut_mj.build_scene``).
        sim: an MjData, or a ``mujoco.batch.Batch`` of the model.

    Raises:
        ValueError: an aircraft of the model has no autopilot instance (the message names it
            and the fix).
    """

    def __init__(self, model: mujoco.MjModel, sim: mujoco.MjData | mjbatch.Batch):
        self.model, self.sim = model, sim
        self.batched = isinstance(sim, mjbatch.Batch)
        self.aircraft = aircraft_in(model)
        if not self.aircraft:
            raise ValueError("the model has no aircraft to fly (build it with hut_mj.load_airframe "
                             "or hut_mj.build_scene)")
        instances = [instance_of(model, a) for a in self.aircraft]
        missing = [a.name for a, i in zip(self.aircraft, instances) if i < 0]
        if missing:
            raise ValueError(
                f"aircraft {', '.join(missing)} of the model has no hut.autopilot instance: "
                "build the model with hut_mj.load_airframe(..., autopilot=True) or "
                "hut_mj.build_scene(..., autopilot=True), or fly it with "
                "control.autopilot.ReferenceLoop")
        self.index = StateIndex(model, self.aircraft)
        self.nsim = sim.nsim if self.batched else 1
        self.count = len(self.aircraft)
        self.n = self.nsim * self.count
        self._adr = np.array([model.plugin_stateadr[i] for i in instances])
        # the envelope and the rate the model was compiled with, not today's gains files
        configs = [model_config(model, i) for i in instances]
        gains = [{key: float(c[key]) for key in SCALAR_KEYS} for c in configs]
        rates = {float(c["rate_hz"]) for c in configs}
        if len(rates) != 1:
            raise ValueError(f"the aircraft's autopilots run at different rates {sorted(rates)} Hz; "
                             "build the model with one rate")
        self.rate_hz = rates.pop()
        self.substeps = int(round(1.0 / (self.rate_hz * model.opt.timestep)))
        self.limits = SetpointLimits([a.airframe for a in self.aircraft] * self.nsim,
                                     gains * self.nsim)
        self._setpoint_columns = self._state("roll_setpoint", "speed_setpoint",
                                             "altitude_setpoint")
        self._queue_columns = self._state("queue_roll", "queue_speed", "queue_altitude")

    def rows(self, field: str) -> np.ndarray:
        """An MjData field as (nsim, ...) rows: the batch's live state views, or the single
        MjData's array with a leading axis of one (a view: writes go to the simulation)."""
        value = getattr(self.sim, field)
        return value if self.batched else value[None]

    def _state(self, *names: str) -> np.ndarray:
        """Index array (A, len(names)) of fields of every instance in plugin_state."""
        return self._adr[:, None] + np.array([_F[n] for n in names])

    def get(self, name: str) -> np.ndarray:
        """A state field of every controller, flat (N,) copy-major."""
        return self.rows("plugin_state")[:, self._adr + _F[name]].reshape(-1)

    def _set(self, name: str, values: np.ndarray, mask: np.ndarray | None = None) -> None:
        state = self.rows("plugin_state")
        values = np.reshape(values, (self.nsim, self.count))
        if mask is None:
            state[:, self._adr + _F[name]] = values
        else:
            mask = np.reshape(mask, (self.nsim, self.count))
            current = state[:, self._adr + _F[name]]
            state[:, self._adr + _F[name]] = np.where(mask, values, current)

    @property
    def time(self) -> float:
        return float(self.rows("time")[0]) if self.batched else float(self.sim.time)

    @property
    def clipped_total(self) -> int:
        return self.limits.clipped_total

    def measure(self) -> Measurement:
        state = self.rows("plugin_state")
        return self.index.measure(self.rows("qpos"), self.rows("qvel"), state)

    def _flat(self, value) -> np.ndarray:
        return np.reshape(np.broadcast_to(np.asarray(value, float), (self.nsim, self.count)),
                          (self.n,))

    def _write(self, columns: np.ndarray, values: np.ndarray) -> None:
        """(3, N) values into the state columns (A, 3) of every copy."""
        state = self.rows("plugin_state")
        state[:, columns] = values.reshape(3, self.nsim, self.count).transpose(1, 2, 0)

    def command(self, roll, speed, altitude) -> SetpointReport:
        """Setpoints for every aircraft (rad, m/s, m): scalars, or (nsim x aircraft) values;
        clipped to each airframe's envelope (``SetpointLimits.apply``).

        Raises:
            ValueError: a non-finite setpoint.
        """
        clipped, report = self.limits.apply(
            self.limits.stack(roll, speed, altitude, (self.nsim, self.count)))
        self._write(self._setpoint_columns, clipped)
        return report

    def queue(self, roll, speed, altitude, periods) -> SetpointReport:
        """Setpoints that replace the current ones once ``periods`` more control periods have
        run (> 0), per controller; 0 cancels a queued change. One change may wait at a time.

        Raises:
            ValueError: a non-finite setpoint, or periods not whole numbers >= 0.
        """
        periods = self._flat(periods)
        if not (np.isfinite(periods).all() and (periods >= 0).all()
                and (periods == np.round(periods)).all()):
            raise ValueError(f"queue periods must be whole numbers >= 0, got {periods.tolist()}")
        clipped, report = self.limits.apply(
            self.limits.stack(roll, speed, altitude, (self.nsim, self.count)))
        self._write(self._queue_columns, clipped)
        self._set("queue", periods)
        return report

    @property
    def setpoints(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(roll, speed, altitude) setpoints, flat (N,)."""
        values = self.rows("plugin_state")[:, self._setpoint_columns]  # (nsim, A, 3)
        return values[..., 0].reshape(-1), values[..., 1].reshape(-1), values[..., 2].reshape(-1)

    @property
    def last_commands(self) -> np.ndarray:
        """(N, 4) aileron, elevator, rudder, throttle of the last control period."""
        return np.stack([self.get(n) for n in ("aileron", "elevator", "rudder", "throttle")], -1)

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Zero the integrators, the phase and any queued change (of the controllers in
        ``mask``, flat (N,), or all): the next step starts a control period."""
        for name in ("roll_integrator", "altitude_integrator", "speed_integrator",
                     "sideslip_integrator", "phase", "queue"):
            self._set(name, np.zeros(self.n), mask)

    def engage(self, on: bool = True, mask: np.ndarray | None = None) -> None:
        """Engage (the autopilot writes the controls) or disengage (controls are left alone)."""
        self._set("engaged", np.full(self.n, 1.0 if on else 0.0), mask)

    def step(self, periods: int = 1) -> None:
        """Advance ``periods`` control periods: one call into MuJoCo."""
        nstep = periods * self.substeps
        if self.batched:
            self.sim.step(nstep=nstep)
        else:
            mujoco.mj_step(self.model, self.sim, nstep=nstep)
