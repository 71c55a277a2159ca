"""NumPy reference implementation of the ``hut.aero`` equations (see ``hut_aero.c``).

The same equations as the C plugin, vectorised over leading batch dimensions, for tests, trim
and the reduced-model identification. Frames: inputs and outputs are in the MuJoCo body frame
(x forward, y left, z up); internally the state is mirrored into the book's x forward, y right,
z down frame, exactly as the plugin does.

The configuration keys and their validity rules are read from the C source, so the plugin and
this module cannot drift apart.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from hut_mj.aero.build import PLUGIN_NAME, SOURCE

_KEY_PATTERN = re.compile(r"X\((\w+), '(\w)'\)")
#: numeric config keys and their rule: 'p' > 0, 'n' >= 0, 'f' finite, 'o' optional (>= 0)
NUMBER_KEYS: dict[str, str] = dict(_KEY_PATTERN.findall(SOURCE.read_text()))
ACTUATOR_KEYS: tuple[str, ...] = ("aileron", "elevator", "rudder", "throttle")
OPTIONAL_DEFAULTS = {"turbulence_sigma": 0.0, "turbulence_length": 200.0, "turbulence_seed": 0.0}

_FLIP = np.array([1.0, -1.0, -1.0])  # FLU <-> FRD mirror, its own inverse


@dataclass(frozen=True)
class AirData:
    """Air-relative quantities: airspeed (m/s), angle of attack and sideslip (rad), and
    dynamic pressure (Pa), each with the batch shape of the inputs."""

    airspeed: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    qbar: np.ndarray


def plugin_config(model: mujoco.MjModel, instance: int) -> dict[str, str]:
    """Return the raw config strings of one ``hut.aero`` instance of a compiled model."""
    start = int(model.plugin_attradr[instance])
    end = (int(model.plugin_attradr[instance + 1]) if instance + 1 < model.nplugin
           else len(model.plugin_attr))
    values = bytes(model.plugin_attr[start:end]).split(b"\0")
    keys = [*NUMBER_KEYS, *ACTUATOR_KEYS]
    return {key: values[i].decode() if i < len(values) else "" for i, key in enumerate(keys)}


def coefficients(model: mujoco.MjModel, instance: int) -> dict[str, float]:
    """Return the numeric coefficients of one ``hut.aero`` instance (optional keys defaulted)."""
    raw = plugin_config(model, instance)
    out = {}
    for key in NUMBER_KEYS:
        text = raw[key].strip()
        out[key] = float(text) if text else OPTIONAL_DEFAULTS[key]
    return out


def stall_blend(alpha, M: float, alpha0: float):
    """Beard & McLain's stall blending sigma(alpha) in [0, 1] (eq. 4.10), in the overflow-free
    form 1 - logistic(-M (alpha - alpha0)) logistic(M (alpha + alpha0))."""
    alpha = np.asarray(alpha, dtype=float)
    logistic = lambda x: 0.5 * (1.0 + np.tanh(0.5 * x))  # noqa: E731
    return 1.0 - logistic(-M * (alpha - alpha0)) * logistic(M * (alpha + alpha0))


def lift_drag(k: Mapping[str, float], alpha, qhat=0.0, elevator=0.0):
    """Lift and drag coefficients (CL, CD) at angle of attack ``alpha`` (rad).

    CL blends the linear attached-flow lift CL_lin into a flat plate past stall; CD blends the
    parabolic polar CDp + CL_lin^2 / (pi e AR) into flat-plate drag CDp + 2 sin^2(alpha).
    """
    alpha = np.asarray(alpha, dtype=float)
    sigma = stall_blend(alpha, k["M"], k["alpha0"])
    sa, ca = np.sin(alpha), np.cos(alpha)
    cl_lin = k["CL0"] + k["CLalpha"] * alpha + k["CLq"] * qhat + k["CLdelta_e"] * elevator
    cl = (1 - sigma) * cl_lin + sigma * 2 * np.where(alpha >= 0, 1.0, -1.0) * sa * sa * ca
    aspect = k["b"] ** 2 / k["S"]
    polar = k["CDp"] + cl_lin**2 / (np.pi * k["e"] * aspect)
    cd = ((1 - sigma) * polar + sigma * (k["CDp"] + 2 * sa * sa) + k["CDq"] * qhat
          + k["CDdelta_e"] * np.abs(elevator))
    return cl, cd


def max_lift_to_drag(k: Mapping[str, float]) -> tuple[float, float]:
    """Return ((L/D)max, CL*) implied by the drag polar: 1 / (2 sqrt(CDp K)) at CL* =
    sqrt(CDp / K), with K = 1 / (pi e AR)."""
    induced = 1.0 / (np.pi * k["e"] * k["b"] ** 2 / k["S"])
    return 1.0 / (2.0 * np.sqrt(k["CDp"] * induced)), float(np.sqrt(k["CDp"] / induced))


def thrust(k: Mapping[str, float], airspeed, throttle):
    """Propeller thrust (N): 0.5 rho S_prop C_prop ((k_motor dt)^2 - Va^2), never negative."""
    airspeed, throttle = np.asarray(airspeed, float), np.asarray(throttle, float)
    t = 0.5 * k["rho"] * k["S_prop"] * k["C_prop"] * ((k["k_motor"] * throttle) ** 2 - airspeed**2)
    return np.maximum(t, 0.0)


def forces_frd(k: Mapping[str, float], velocity, omega, deflection):
    """Force and moment in the book's frame (x forward, y right, z down).

    Args:
        k: coefficients (see ``coefficients``).
        velocity: (..., 3) air-relative velocity (u, v, w), m/s.
        omega: (..., 3) body rates (p, q, r), rad/s.
        deflection: (..., 4) aileron, elevator, rudder (rad) and throttle (0..1).

    Returns:
        (force (..., 3) N, moment (..., 3) N m, AirData).
    """
    velocity, omega = np.asarray(velocity, float), np.asarray(omega, float)
    deflection = np.asarray(deflection, float)
    u, v, w = np.moveaxis(velocity, -1, 0)
    p, q, r = np.moveaxis(omega, -1, 0)
    da, de, dr, dt = np.moveaxis(deflection, -1, 0)
    va = np.sqrt(u * u + v * v + w * w)
    moving = va >= 1e-9
    safe_va = np.where(moving, va, 1.0)
    alpha = np.where(moving, np.arctan2(w, u), 0.0)
    beta = np.where(moving, np.arcsin(np.clip(v / safe_va, -1, 1)), 0.0)
    qbar = np.where(moving, 0.5 * k["rho"] * va * va, 0.0)
    S, b, c = k["S"], k["b"], k["c"]
    ph, qh, rh = b * p / (2 * safe_va), c * q / (2 * safe_va), b * r / (2 * safe_va)

    cl, cd = lift_drag(k, alpha, qh, de)
    cy = (k["CY0"] + k["CYbeta"] * beta + k["CYp"] * ph + k["CYr"] * rh + k["CYdelta_a"] * da
          + k["CYdelta_r"] * dr)
    cr = (k["Cl0"] + k["Clbeta"] * beta + k["Clp"] * ph + k["Clr"] * rh + k["Cldelta_a"] * da
          + k["Cldelta_r"] * dr)
    cm = k["Cm0"] + k["Cmalpha"] * alpha + k["Cmq"] * qh + k["Cmdelta_e"] * de
    cn = (k["Cn0"] + k["Cnbeta"] * beta + k["Cnp"] * ph + k["Cnr"] * rh + k["Cndelta_a"] * da
          + k["Cndelta_r"] * dr)
    sa, ca = np.sin(alpha), np.cos(alpha)
    force = np.stack([thrust(k, va, dt) + qbar * S * (-cd * ca + cl * sa),
                      qbar * S * cy,
                      qbar * S * (-cd * sa - cl * ca)], axis=-1)
    moment = np.stack([qbar * S * b * cr, qbar * S * c * cm, qbar * S * b * cn], axis=-1)
    return force, moment, AirData(va, alpha, beta, qbar)


def forces_body(k: Mapping[str, float], velocity, omega, deflection):
    """``forces_frd`` with velocity, rates, force and moment in the MuJoCo body frame (FLU)."""
    force, moment, air = forces_frd(k, np.asarray(velocity) * _FLIP, np.asarray(omega) * _FLIP,
                                    deflection)
    return force * _FLIP, moment * _FLIP, air


# ----------------------------------------------------------------------------- MuJoCo state


def instance_of(model: mujoco.MjModel, body: int) -> int:
    """The ``hut.aero`` instance on ``body``; raises ValueError if it has none."""
    instance = int(model.body_plugin[body])
    if instance < 0:
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body)
        raise ValueError(f"body {name!r} carries no {PLUGIN_NAME} plugin")
    return instance


def actuator_ids(model: mujoco.MjModel, body: int) -> list[int]:
    """Actuator ids of (aileron, elevator, rudder, throttle), resolved in the body's namespace
    exactly as the plugin resolves them."""
    raw = plugin_config(model, instance_of(model, body))
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body) or ""
    prefix = name[: name.rfind("/") + 1]
    return [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, prefix + raw[key])
            for key in ACTUATOR_KEYS]


def actuator_values(model: mujoco.MjModel, data: mujoco.MjData, ids) -> np.ndarray:
    """Current deflections/throttle: an actuator's last activation, else its clamped control."""
    out = []
    for i in ids:
        adr = model.actuator_actadr[i]
        if adr >= 0:
            out.append(data.act[adr + model.actuator_actnum[i] - 1])
        else:
            u = data.ctrl[i]
            if model.actuator_ctrllimited[i]:
                u = np.clip(u, *model.actuator_ctrlrange[i])
            out.append(u)
    return np.array(out, dtype=float)


def air_relative_state(model: mujoco.MjModel, data: mujoco.MjData, body: int):
    """Air-relative velocity and body rates of ``body``'s centre of mass, in its frame (FLU).

    Requires the velocity stage (``mj_forward`` or ``mj_step1``) to be current. Subtracts the
    model wind and the plugin's turbulence gust, as the plugin does.
    """
    R = data.xmat[body].reshape(3, 3)
    root = model.body_rootid[body]
    cvel = data.cvel[body]
    vel_w = cvel[3:] + np.cross(cvel[:3], data.subtree_com[body] - data.subtree_com[root])
    instance = instance_of(model, body)
    gust = data.plugin_state[model.plugin_stateadr[instance]:][:3]
    velocity = R.T @ (vel_w - model.opt.wind) - gust
    return velocity, R.T @ cvel[:3]


def body_wrench(model: mujoco.MjModel, data: mujoco.MjData, body: int):
    """(force, moment, AirData) of the reference equations for ``body`` in its frame (FLU)."""
    k = coefficients(model, instance_of(model, body))
    velocity, omega = air_relative_state(model, data, body)
    deflection = actuator_values(model, data, actuator_ids(model, body))
    return forces_body(k, velocity, omega, deflection)


def generalized_force(model: mujoco.MjModel, data: mujoco.MjData, body: int) -> np.ndarray:
    """The reference wrench of ``body`` as a generalised force (nv,), applied at its centre of
    mass with ``mj_applyFT``: what the plugin adds to ``qfrc_passive``."""
    force, moment, _ = body_wrench(model, data, body)
    R = data.xmat[body].reshape(3, 3)
    qfrc = np.zeros(model.nv)
    mujoco.mj_applyFT(model, data, R @ force, R @ moment, data.subtree_com[body].copy(), body,
                      qfrc)
    return qfrc
