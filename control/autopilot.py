"""Cascaded autopilots: roll, speed and altitude setpoints in, surfaces and throttle out.

Everything above this layer (learned policies, the MPC, the human operator) commands setpoints,
never surfaces. Per aircraft (book frame: roll > 0 right wing down, pitch > 0 nose up):

  aileron  = kp (roll_c - roll) - kd p + ki int(roll_c - roll)          roll-rate damping
  elevator = de*(V_c) + kp (pitch_c - pitch) - kd q                      pitch attitude
  pitch_c  = pitch*(V_c) + kp e_h + ki int e_h - kd climb_rate          altitude hold
  throttle = dt*(V_c) + kp (V_c - V) + ki int(V_c - V)                   airspeed hold
  (x*(V_c): the level trim at the speed setpoint, as feedforward)

Protections: the bank is limited so the turn keeps a 1.2 margin on the stall speed at the
current airspeed, and an angle-of-attack limiter pushes the nose down past alpha_limit.
  rudder   = kb beta + ki int beta + kr (r - r_turn)                     yaw damper + coordination
             with r_turn = (g / V) sin(roll) cos(pitch), the yaw rate of a coordinated turn

Gains per airframe come from ``control.gains`` (successive loop closure). Integrators stop while
their output saturates (anti-windup), and outputs saturate at the actuator limits.

Everything is vectorised: ``Autopilot`` holds N controllers (any mix of airframes) as arrays and
one call computes all of them, so it runs over a whole team and across a ``mujoco.batch.Batch``
at once. ``ClosedLoop`` couples it to a MuJoCo model at its own control rate (50 Hz by default)
below the physics rate (200 Hz).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch as mjbatch

import hut_mj
from control.gains import Gains, design_gains
from hut_mj.aero import reference

#: altitude errors beyond this (m) saturate the altitude loop's proportional term, and its
#: integrator runs only inside it, so a large altitude change is a steady climb, not a windup
ALTITUDE_HOLD_ZONE = 25.0
GRAVITY = 9.81
ROLL_INTEGRATOR_ZONE = np.radians(3.0)
SPEED_INTEGRATOR_ZONE = 1.5  # m/s


@dataclass(frozen=True)
class Measurement:
    """What the autopilot sees of N aircraft, arrays of shape (N,), book-frame angles/rates."""

    roll: np.ndarray
    pitch: np.ndarray
    heading: np.ndarray   # counter-clockwise from world +x (hut_mj convention)
    p: np.ndarray
    q: np.ndarray
    r: np.ndarray
    airspeed: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    altitude: np.ndarray  # centre of mass z, m
    climb_rate: np.ndarray
    position: np.ndarray  # (N, 3) centre of mass, world
    velocity: np.ndarray  # (N, 3) centre of mass, world (ground-relative)

    @property
    def course(self) -> np.ndarray:
        """Direction of the horizontal ground velocity, counter-clockwise from +x."""
        return np.arctan2(self.velocity[:, 1], self.velocity[:, 0])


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


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis (np.cross costs more for small arrays)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _matvec(m: np.ndarray, v: np.ndarray, transpose: bool = False) -> np.ndarray:
    """``m @ v`` (or ``m^T @ v``) over the last axes of (..., 3, 3) and (..., 3), written out
    element by element. ``np.einsum`` picks its inner loop by the array's size, so the same
    row could round differently in a batch of 1 and a batch of N; elementwise products and
    sums round the same at any size, which keeps the batch bit-identical to single copies."""
    out = np.empty(np.broadcast_shapes(m.shape[:-1], v.shape))
    for i in range(3):
        row = m[..., :, i] if transpose else m[..., i, :]
        out[..., i] = row[..., 0] * v[..., 0] + row[..., 1] * v[..., 1] + row[..., 2] * v[..., 2]
    return out


def _quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """(..., 4) quaternions (w, x, y, z) to (..., 3, 3) rotation matrices."""
    w, x, y, z = np.moveaxis(quat, -1, 0)
    norm = np.sqrt(w * w + x * x + y * y + z * z)  # elementwise: the same rounding at any batch size
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


class StateIndex:
    """Index arrays to read every aircraft of a model out of qpos/qvel/plugin_state rows."""

    def __init__(self, model: mujoco.MjModel, aircraft: Sequence[hut_mj.Aircraft]):
        self.aircraft = list(aircraft)
        self.qpos = np.array([a.qpos for a in aircraft])
        self.dof = np.array([a.dof for a in aircraft])
        self.cg = np.array([a.cg_offset for a in aircraft])
        self.actuators = np.array([a.actuators for a in aircraft])  # (A, 4)
        self.gust = np.array([model.plugin_stateadr[reference.instance_of(model, a.body)]
                              if model.body_plugin[a.body] >= 0 else -1 for a in aircraft])
        self.wind = np.array(model.opt.wind)

    def measure(self, qpos: np.ndarray, qvel: np.ndarray,
                plugin_state: np.ndarray | None) -> Measurement:
        """Measure from state rows (S, nq), (S, nv), (S, nplugin_state); N = S x aircraft."""
        pos = qpos[:, self.qpos[:, None] + np.arange(3)]            # (S, A, 3)
        quat = qpos[:, self.qpos[:, None] + np.arange(3, 7)]
        vel = qvel[:, self.dof[:, None] + np.arange(3)]
        omega = qvel[:, self.dof[:, None] + np.arange(3, 6)]        # body frame, FLU
        R = _quat_to_matrix(quat)                                   # (S, A, 3, 3)
        arm = _matvec(R, self.cg)
        cg_pos = pos + arm
        omega_w = _matvec(R, omega)
        cg_vel = vel + _cross(omega_w, arm)
        air_w = cg_vel - self.wind
        air_b = _matvec(R, air_w, transpose=True)                   # R^T v
        if plugin_state is not None and (self.gust >= 0).all():
            air_b = air_b - plugin_state[:, self.gust[:, None] + np.arange(3)]
        u, v, w = air_b[..., 0], -air_b[..., 1], -air_b[..., 2]     # book frame
        speed = np.sqrt(u * u + v * v + w * w)
        safe = np.maximum(speed, 1e-9)
        heading = np.arctan2(R[..., 1, 0], R[..., 0, 0])
        pitch = np.arcsin(np.clip(R[..., 2, 0], -1, 1))
        roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
        flat = lambda x: x.reshape(-1)  # noqa: E731
        return Measurement(
            roll=flat(roll), pitch=flat(pitch), heading=flat(heading), p=flat(omega[..., 0]),
            q=flat(-omega[..., 1]), r=flat(-omega[..., 2]), airspeed=flat(speed),
            alpha=flat(np.arctan2(w, u)), beta=flat(np.arcsin(np.clip(v / safe, -1, 1))),
            altitude=flat(cg_pos[..., 2]), climb_rate=flat(cg_vel[..., 2]),
            position=cg_pos.reshape(-1, 3), velocity=cg_vel.reshape(-1, 3))


class Autopilot:
    """N cascaded autopilots as arrays; ``airframes`` gives each one's airframe.

    Args:
        airframes: airframe of each controlled aircraft (N entries, any mix).
        rate_hz: control rate; the integrators use its period.
    """

    def __init__(self, airframes: Sequence[str], rate_hz: float = 50.0):
        if rate_hz <= 0 or not np.isfinite(rate_hz):
            raise ValueError(f"rate_hz must be a positive number, got {rate_hz}")
        self.airframes = list(airframes)
        self.n = len(self.airframes)
        self.dt = 1.0 / rate_hz
        gains = [design_gains(a) for a in self.airframes]
        field = lambda name: np.array([getattr(g, name) for g in gains], float)  # noqa: E731
        self._g = {name: field(name) for name in Gains.__dataclass_fields__
                   if name not in ("airframe", "design", "limits_low", "limits_high",
                                   "speed_band")
                   and not name.startswith("schedule_")}
        self._schedule = {name: np.array([getattr(g, f"schedule_{name}") for g in gains])
                          for name in ("speed", "pitch", "throttle", "elevator")}
        self.low = np.array([g.limits_low for g in gains])
        self.high = np.array([g.limits_high for g in gains])
        self.max_bank = np.array([g.design.max_bank for g in gains])
        self.max_pitch = np.array([g.design.max_pitch for g in gains])
        self.alt_low = np.array([g.design.min_altitude for g in gains])
        self.alt_high = np.array([g.design.max_altitude for g in gains])
        self.speed_low = np.array([g.speed_band[0] for g in gains])
        self.speed_high = np.array([g.speed_band[1] for g in gains])
        self.roll_setpoint = np.zeros(self.n)
        self.speed_setpoint = self._g["cruise_speed"].copy()
        self.altitude_setpoint = np.full(self.n, 500.0)
        self.clipped_total = 0
        self._warned: set[str] = set()
        self._update_feedforward()
        self.reset()

    # ---------------------------------------------------------------- setpoints

    def command(self, roll, speed, altitude) -> SetpointReport:
        """Set the setpoints (rad, m/s, m; scalars or (N,) arrays), clipped to each airframe's
        limits (max bank, speed band, altitude band). Returns which were clipped.

        The first clip of each kind (roll, speed, altitude) on this autopilot is said once, as a
        ``SetpointClippedWarning`` naming the aircraft, the value asked and the limit applied;
        later clips are only counted in ``clipped_total``.

        Raises:
            ValueError: a non-finite setpoint (the message names the aircraft index).
        """
        values = {}
        for name, value in (("roll", roll), ("speed", speed), ("altitude", altitude)):
            array = np.broadcast_to(np.asarray(value, dtype=float), (self.n,)).copy()
            bad = np.flatnonzero(~np.isfinite(array))
            if bad.size:
                raise ValueError(
                    f"non-finite {name} setpoint for aircraft {bad.tolist()} "
                    f"({[self.airframes[i] for i in bad]}): {array[bad].tolist()}; "
                    "setpoints must be finite numbers")
            values[name] = array
        clipped_roll = np.clip(values["roll"], -self.max_bank, self.max_bank)
        clipped_speed = np.clip(values["speed"], self.speed_low, self.speed_high)
        clipped_alt = np.clip(values["altitude"], self.alt_low, self.alt_high)
        report = SetpointReport(roll=clipped_roll != values["roll"],
                                speed=clipped_speed != values["speed"],
                                altitude=clipped_alt != values["altitude"])
        self.clipped_total += int(report.roll.sum() + report.speed.sum() + report.altitude.sum())
        for name, mask, asked, applied, unit in (
                ("roll", report.roll, values["roll"], clipped_roll, "rad"),
                ("speed", report.speed, values["speed"], clipped_speed, "m/s"),
                ("altitude", report.altitude, values["altitude"], clipped_alt, "m")):
            if mask.any() and name not in self._warned:
                self._warned.add(name)
                i = int(np.flatnonzero(mask)[0])
                warnings.warn(
                    f"{name} setpoint {asked[i]:.6g} {unit} of aircraft {i} ({self.airframes[i]}) "
                    f"is outside its envelope and was clipped to {applied[i]:.6g} {unit}"
                    f"{f' ({int(mask.sum())} aircraft this call)' if mask.sum() > 1 else ''}; "
                    f"said once per autopilot, later clips are counted in clipped_total",
                    SetpointClippedWarning, stacklevel=2)
        self.roll_setpoint, self.speed_setpoint = clipped_roll, clipped_speed
        self.altitude_setpoint = clipped_alt
        self._update_feedforward()
        return report

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Zero the integrators (of the aircraft in ``mask``, or all)."""
        if mask is None:
            mask = np.ones(self.n, bool)
        for name in ("_roll_int", "_alt_int", "_speed_int", "_beta_int"):
            if not hasattr(self, name):
                setattr(self, name, np.zeros(self.n))
            getattr(self, name)[mask] = 0.0

    # ---------------------------------------------------------------- control law

    def _update_feedforward(self) -> None:
        """Level trims (pitch, throttle, elevator) at the speed setpoints, interpolated in
        the trim schedule; recomputed when the setpoints change, not every period."""
        grid, speed = self._schedule["speed"], self.speed_setpoint
        i = np.clip(np.sum(grid <= speed[:, None], axis=1) - 1, 0, grid.shape[1] - 2)
        rows = np.arange(self.n)
        lo, hi = grid[rows, i], grid[rows, i + 1]
        w = np.clip((speed - lo) / (hi - lo), 0.0, 1.0)
        self._ff = {name: self._schedule[name][rows, i] * (1 - w)
                    + self._schedule[name][rows, i + 1] * w
                    for name in ("pitch", "throttle", "elevator")}

    def __call__(self, m: Measurement) -> np.ndarray:
        """One control period: return (N, 4) aileron, elevator, rudder, throttle commands."""
        g, dt = self._g, self.dt
        lo, hi = self.low, self.high

        def saturate(raw, column):
            out = np.minimum(np.maximum(raw, lo[:, column]), hi[:, column])
            return out, out != raw

        def integrate(acc, error, saturated, output_sign):
            # conditional integration: freeze when saturated and the error pushes further
            pushing = saturated & (np.sign(error * output_sign) == np.sign(acc * output_sign))
            return np.where(pushing, acc, acc + error * dt)

        # roll -> aileron, the bank limited so the turn's load factor 1 / cos(roll) keeps a
        # 1.2 margin on the stall speed at the current airspeed (stall protection)
        margin = (1.2 * g["stall_speed"] / np.maximum(m.airspeed, 1.0)) ** 2
        bank_limit = np.minimum(self.max_bank, np.arccos(np.clip(margin, 0.0, 1.0)))
        roll_error = np.clip(self.roll_setpoint, -bank_limit, bank_limit) - m.roll
        aileron, sat_a = saturate(g["roll_kp"] * roll_error - g["roll_kd"] * m.p
                                  + g["roll_ki"] * self._roll_int, 0)
        # the integrator trims out the last degrees only (dihedral and spiral moments): running
        # it through the whole step would add overshoot
        near = np.abs(roll_error) < ROLL_INTEGRATOR_ZONE
        self._roll_int = np.where(near, integrate(self._roll_int, roll_error, sat_a, g["roll_ki"]),
                                  self._roll_int)

        # altitude -> pitch -> elevator
        alt_error = self.altitude_setpoint - m.altitude
        in_zone = np.abs(alt_error) < ALTITUDE_HOLD_ZONE
        alt_error_c = np.clip(alt_error, -ALTITUDE_HOLD_ZONE, ALTITUDE_HOLD_ZONE)
        pitch_raw = (self._ff["pitch"] + g["altitude_kp"] * alt_error_c
                     + g["altitude_ki"] * self._alt_int - g["altitude_kd"] * m.climb_rate)
        pitch_c = np.clip(pitch_raw, -self.max_pitch, self.max_pitch)
        sat_p = pitch_c != pitch_raw
        self._alt_int = np.where(in_zone, integrate(self._alt_int, alt_error, sat_p, 1.0),
                                 self._alt_int)
        # angle-of-attack limiter: past alpha_limit the pitch loop may not ask for more nose-up
        # (in a steep bank, pitching up mostly raises alpha) and the excess pushes the nose
        # down at twice the pitch gain; sign(kp) is the nose-up direction of the elevator
        excess = np.maximum(m.alpha - g["alpha_limit"], 0.0)
        pitch_term = g["pitch_kp"] * (pitch_c - m.pitch)
        nose_up = pitch_term * np.sign(g["pitch_kp"]) > 0
        pitch_term = np.where((excess > 0) & nose_up, 0.0, pitch_term)
        elevator, _ = saturate(self._ff["elevator"] + pitch_term
                               - g["pitch_kd"] * m.q - 2.0 * g["pitch_kp"] * excess, 1)

        # airspeed -> throttle: trim feedforward + P is a first-order loop; a slow integrator
        speed_error = self.speed_setpoint - m.airspeed
        throttle, sat_t = saturate(self._ff["throttle"]
                                   + g["speed_kp"] * speed_error
                                   + g["speed_ki"] * self._speed_int, 3)
        near = np.abs(speed_error) < SPEED_INTEGRATOR_ZONE  # no windup during big changes
        self._speed_int = np.where(near, integrate(self._speed_int, speed_error, sat_t,
                                                   g["speed_ki"]), self._speed_int)

        # yaw damper and sideslip -> rudder
        r_turn = GRAVITY / np.maximum(m.airspeed, 1.0) * np.sin(m.roll) * np.cos(m.pitch)
        rudder, sat_r = saturate(g["sideslip_kp"] * m.beta + g["sideslip_ki"] * self._beta_int
                                 + g["yaw_damper"] * (m.r - r_turn), 2)
        self._beta_int = integrate(self._beta_int, m.beta, sat_r, g["sideslip_ki"])
        return np.stack([aileron, elevator, rudder, throttle], axis=-1)


class ClosedLoop:
    """An ``Autopilot`` flying every aircraft of a model: one MjData, or a Batch.

    Each ``step()`` is one control period: measure, compute commands, write the controls, and
    advance the physics by ``substeps`` = physics rate / control rate.

    Args:
        model: a model from ``hut_mj.load_airframe`` or ``hut_mj.build_scene``.
        sim: an MjData, or a ``mujoco.batch.Batch`` of the model.
        rate_hz: control rate; must divide the physics rate.
    """

    def __init__(self, model: mujoco.MjModel, sim: mujoco.MjData | mjbatch.Batch,
                 rate_hz: float = 50.0):
        substeps = 1.0 / (rate_hz * model.opt.timestep)
        if abs(substeps - round(substeps)) > 1e-9 or round(substeps) < 1:
            raise ValueError(f"control rate {rate_hz} Hz must divide the physics rate "
                             f"{1 / model.opt.timestep:g} Hz")
        self.model, self.sim = model, sim
        self.substeps = int(round(substeps))
        self.batched = isinstance(sim, mjbatch.Batch)
        self.aircraft = hut_mj.aircraft_in(model)
        self.index = StateIndex(model, self.aircraft)
        self.nsim = sim.nsim if self.batched else 1
        self.autopilot = Autopilot([a.airframe for a in self.aircraft] * self.nsim, rate_hz)
        self.last_commands = np.zeros((self.autopilot.n, 4))

    def rows(self, field: str) -> np.ndarray:
        """An MjData field as (nsim, ...) rows: the batch's live state views, or the single
        MjData's array with a leading axis of one (a view: writes go to the simulation)."""
        value = getattr(self.sim, field)
        return value if self.batched else value[None]

    @property
    def time(self) -> float:
        return float(self.rows("time")[0]) if self.batched else float(self.sim.time)

    def measure(self) -> Measurement:
        state = self.rows("plugin_state") if self.model.npluginstate else None
        return self.index.measure(self.rows("qpos"), self.rows("qvel"), state)

    def command(self, roll, speed, altitude) -> SetpointReport:
        """Setpoints for every aircraft: scalars, or arrays of (nsim x naircraft) values."""
        shape = (self.autopilot.n,)
        flat = [np.reshape(np.broadcast_to(np.asarray(v, float),
                                           (self.nsim, len(self.aircraft))), shape)
                for v in (roll, speed, altitude)]
        return self.autopilot.command(*flat)

    def step(self, periods: int = 1) -> None:
        for _ in range(periods):
            commands = self.autopilot(self.measure())
            self.last_commands = commands
            ctrl = self.rows("ctrl")
            ctrl[:, self.index.actuators] = commands.reshape(self.nsim, len(self.aircraft), 4)
            if self.batched:
                self.sim.step(nstep=self.substeps)
            else:
                mujoco.mj_step(self.model, self.sim, nstep=self.substeps)
