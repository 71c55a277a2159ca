"""Nonlinear MPC follower for the flocking task, in CasADi over the identified reduced model.

Formulation (one problem per follower and copy, solved every decision, ``dt`` = 0.5 s):

* **Frame.** The follower's frame at the decision instant: the follower at the origin heading 0
  (x forward, y left, heading counter-clockwise, as ``hut_mj``). Its reduced state
  (``control.reduced``: x, y, heading, roll, roll rate, speed) is (0, 0, 0, observed roll,
  estimated roll rate, observed airspeed); the roll rate is not observed and is taken from the
  model: the roll rate the previous solution predicted for this instant (0 after ``reset``).
* **Leader prediction** (the assumption): from its broadcast state (relative position, heading
  difference, roll, speed, roll setpoint) the leader is predicted with the MAV's reduced model
  holding its **broadcast roll setpoint and its current speed constant over the horizon**, from
  its observed roll with zero roll rate. Its manoeuvre schedule is not known to the follower,
  so a new manoeuvre is only seen when it is broadcast.
* **Multiple shooting.** Decision variables: the stage states z_0..z_N (the reduced state plus
  the previous setpoint pair, so rate limits are stage-local) and the setpoints u_0..u_{N-1}
  (roll setpoint rad, speed setpoint m/s); constraints z_0 = current state, z_{k+1} = F(z_k, u_k).
  F is exact for the linear roll (second order) and speed (first order) subsystems over the
  interval and RK4 for the kinematics driven by them, one step per decision, where plain RK4
  with one 0.5 s step is unstable on the UAV's fast roll mode.
* **Coarse tail.** After the ``horizon`` decisions, ``tail_stages`` (default 4) stages of
  ``tail_dt`` (default 2 s) each, one RK4 step (roll and speed still exact), cost weighted and
  rate limits scaled by ``tail_dt / dt``: a 12 s horizon. With the 4 s horizon alone a leader
  150+ m away barely changes the cost and the solver sat in a local optimum (full roll at
  minimum speed) while the leader flew away; the tail makes closing in pay.
* **Limits.** Input bounds = the task's action bounds (roll +-30 deg, speed in the UAV_Z band
  19..40 m/s); rate limits |u_k - u_{k-1}| <= (``roll_step``, ``speed_step``) per decision,
  u_{-1} the previously commanded setpoint.
* **Cost** (matches the task's reward, summed over the predicted decisions 1..N): the distance
  outside the ring [d1, d2] over d2, smoothed (hyperbolic abs and hinge, ``smoothing`` metres),
  plus 0.1 |heading difference| / pi (smoothed as 2 |sin(diff / 2)|, periodic), plus small
  effort (roll setpoint^2) and rate (setpoint changes^2) terms. Weights in ``MPCWeights``.
* **Solver.** Default ``"fatrop"``: CasADi's interface to fatrop, an interior-point solver that
  exploits the optimal-control (stage-wise) structure with a Riccati recursion, exact Hessian,
  tolerance 1e-6, initial barrier 1e-3, at most 100 iterations, warm started from the previous
  solution shifted one decision (the fine stages; the coarse tail's guess is kept in place,
  which takes fewer iterations than shifting it). ``"sqp"`` (``sqpmethod`` + ``qrqp``, exact
  Hessian with eigenvalue clipping, primal-dual warm start) is the alternative; ``"ipopt"`` is
  the plain IPOPT baseline of the same NLP. Measured numbers: ``docs/mpc.md``.
* **Robustness.** A failed solve (not converged, an exception, a non-finite output) counts in
  ``failures`` and commands a safe setpoint: the previous solution's input planned for this
  decision if there is one, else roll 0 at the leader's speed, clipped to the input and rate
  limits. ``__call__`` never raises on a solver failure.

The formulation and its tuning are an ``MPCConfig``. ``hut_mj.bench.mpc`` (``hut bench mpc``;
its goals ``MPC_GOAL_MEDIAN_MS`` / ``MPC_GOAL_P95_MS`` and table ``format_mpc`` live there too)
times the MPC against the IPOPT baseline on a recorded episode. The follower registers in
``control.registry`` as ``mpc`` (domain ``flocking``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from control import reduced, registry
from control.observations import flocking

GRAVITY = reduced.GRAVITY
NX = 6   # reduced state
NZ = 8   # stage state: reduced state + previous setpoint (roll, speed)
NU = 2   # (roll setpoint, speed setpoint)
NL = 6   # leader broadcast: forward, left, heading difference, roll, speed, roll setpoint

SOLVERS = ("fatrop", "sqp", "ipopt")


@dataclass(frozen=True)
class MPCWeights:
    """Cost weights, in reward units per predicted decision.

    Attributes:
        ring: scales the task's ring term (distance outside the ring over its outer radius).
        heading: scales the task's heading term.
        roll: roll setpoint^2 (rad^2).
        roll_rate: roll setpoint change^2 per decision (rad^2).
        speed: the speed setpoint's distance to the leader's speed, squared ((m/s)^2).
        speed_rate: speed setpoint change^2 per decision ((m/s)^2).
    """

    ring: float = 1.0
    heading: float = 1.0
    roll: float = 0.01
    roll_rate: float = 0.02
    speed: float = 1e-4
    speed_rate: float = 2e-3


@dataclass(frozen=True)
class MPCConfig:
    """The MPC's formulation and tuning (see the module docstring); the defaults are the
    shipped follower's. Followers with equal configs share one symbolic problem.

    Attributes:
        horizon: predicted decisions (8: 4 s at ``dt`` = 0.5 s).
        dt: decision interval of the task (s, ``control.observations.flocking``'s).
        weights: cost weights.
        roll_step: largest roll setpoint change per decision (rad, 15 deg).
        speed_step: largest speed setpoint change per decision (m/s).
        max_roll: roll setpoint bound (rad, the task's 30 deg).
        speed_band: speed setpoint bounds (m/s, UAV_Z's 19..40).
        ring: (d1, d2) m, the task's ring.
        smoothing: metres over which the ring's corners are rounded.
        airframe: the reduced model the follower is predicted with.
        leader_airframe: the reduced model the leader is predicted with.
        tail_stages: coarse stages after the horizon, each ``tail_dt`` long with its setpoint
            held, cost weighted and rate limits scaled by ``tail_dt / dt``: the 12 s horizon
            that makes a far-away leader pull.
        tail_dt: length of a coarse stage (s).
        tail_substeps: RK4 sub-steps of a coarse stage's kinematics (roll and speed are exact
            anyway).
        shift_tail: shift the warm start's coarse stages by one decision too (False: keep them
            where they were).

    Raises:
        ValueError: ``horizon`` < 1.
    """

    horizon: int = 8
    dt: float = flocking.DECISION_INTERVAL
    weights: MPCWeights = MPCWeights()
    roll_step: float = math.radians(15)
    speed_step: float = 3.0
    max_roll: float = flocking.MAX_ROLL
    speed_band: tuple[float, float] = (19.0, 40.0)
    ring: tuple[float, float] = flocking.RING
    smoothing: float = 2.0
    airframe: str = "uav_z"
    leader_airframe: str = "mav"
    tail_stages: int = 4
    tail_dt: float = 2.0
    tail_substeps: int = 1
    shift_tail: bool = False

    def __post_init__(self) -> None:
        if self.horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {self.horizon}")
        # stored as plain ints, floats and tuples whatever was given (numpy scalars, lists):
        # hashable, the key of the shared problem
        for name, kind in (("horizon", int), ("dt", float), ("roll_step", float),
                           ("speed_step", float), ("max_roll", float), ("smoothing", float),
                           ("tail_stages", int), ("tail_dt", float), ("tail_substeps", int),
                           ("shift_tail", bool)):
            object.__setattr__(self, name, kind(getattr(self, name)))
        for name in ("speed_band", "ring"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))

    @property
    def stage_dts(self) -> tuple[float, ...]:
        """Length of every stage (s): the horizon's decisions, then the coarse tail."""
        return (self.dt,) * self.horizon + (self.tail_dt,) * self.tail_stages


def exact_step(params: reduced.ReducedParams, dt: float, substeps: int = 1):
    """``casadi.Function`` F(x[6], u[2]) -> x after ``dt`` with the setpoint held.

    The roll (second order) and speed (first order) subsystems are linear with a constant
    input, so they are advanced exactly (matrix exponential); position and heading are
    integrated by RK4 with roll and speed evaluated exactly at the RK4 stage times.
    """
    import casadi as ca
    from scipy.linalg import expm

    w, zeta, tau = params.roll_omega, params.roll_zeta, params.speed_tau
    a = np.array([[0.0, 1.0], [-w * w, -2.0 * zeta * w]])
    h = dt / substeps
    e_half, e_full = ca.DM(expm(a * h / 2)), ca.DM(expm(a * h))
    d_half, d_full = math.exp(-h / 2 / tau), math.exp(-h / tau)
    x = ca.SX.sym("x", NX)
    u = ca.SX.sym("u", NU)
    px, py, psi, roll, rate, v = (x[i] for i in range(NX))
    for _ in range(substeps):
        s0 = ca.vertcat(roll - u[0], rate)
        s_half, s_full = e_half @ s0, e_full @ s0
        roll_half, roll_full = s_half[0] + u[0], s_full[0] + u[0]
        v_half, v_full = u[1] + (v - u[1]) * d_half, u[1] + (v - u[1]) * d_full
        turn0 = -(GRAVITY / ca.fmax(v, 1.0)) * ca.tan(roll)
        turn_half = -(GRAVITY / ca.fmax(v_half, 1.0)) * ca.tan(roll_half)
        turn_full = -(GRAVITY / ca.fmax(v_full, 1.0)) * ca.tan(roll_full)
        psi_a, psi_b, psi_c = psi + h / 2 * turn0, psi + h / 2 * turn_half, psi + h * turn_half
        px = px + h / 6 * (v * ca.cos(psi) + 2 * v_half * (ca.cos(psi_a) + ca.cos(psi_b))
                           + v_full * ca.cos(psi_c))
        py = py + h / 6 * (v * ca.sin(psi) + 2 * v_half * (ca.sin(psi_a) + ca.sin(psi_b))
                           + v_full * ca.sin(psi_c))
        psi = psi + h / 6 * (turn0 + 4 * turn_half + turn_full)
        roll, rate, v = roll_full, s_full[1], v_full
    return ca.Function("exact_step", [x, u], [ca.vertcat(px, py, psi, roll, rate, v)],
                       ["x", "u"], ["x_next"])


def _smooth_abs(x, eps):
    import casadi as ca
    return ca.sqrt(x * x + eps * eps) - eps


def _smooth_hinge(x, eps):
    import casadi as ca
    return 0.5 * (x + ca.sqrt(x * x + eps * eps))


class _Problem:
    """The multiple-shooting NLP of one config (symbolic, solver-independent)."""

    def __init__(self, c: MPCConfig):
        import casadi as ca

        self.config = c
        weights = c.weights
        dts = c.stage_dts
        n = len(dts)
        follower = exact_step(reduced.load_params(c.airframe), c.dt)
        leader = exact_step(reduced.load_params(c.leader_airframe), c.dt)
        steps = {c.dt: (follower, leader)}
        for length in set(dts) - {c.dt}:
            sub = c.tail_substeps
            steps[length] = (exact_step(reduced.load_params(c.airframe), length, sub),
                             exact_step(reduced.load_params(c.leader_airframe), length, sub))
        self.stage_follower = [steps[length][0] for length in dts]
        self.stage_leader = [steps[length][1] for length in dts]
        z = [ca.SX.sym(f"z{k}", NZ) for k in range(n + 1)]
        u = [ca.SX.sym(f"u{k}", NU) for k in range(n)]
        p_z0 = ca.SX.sym("z0", NZ)
        p_leader = ca.SX.sym("leader", NL)
        d1, d2 = c.ring
        middle, half = (d1 + d2) / 2, (d2 - d1) / 2
        eps = c.smoothing
        lx = ca.vertcat(p_leader[0], p_leader[1], p_leader[2], p_leader[3], 0.0, p_leader[4])
        lu = ca.vertcat(p_leader[5], p_leader[4])
        # constraint order per stage k: gap-closing z_{k+1} - F(z_k, u_k) first, then the
        # stage's path constraints (k = 0: z_0 = current state; the rate limits), as fatrop's
        # structure detection requires; the other solvers do not care
        cost, g, lbg, ubg = 0, [], [], []
        for k in range(n):
            scale = dts[k] / c.dt  # a coarse tail stage stands for `scale` decisions
            rate_bound = [c.roll_step * scale, c.speed_step * scale]
            x_next = self.stage_follower[k](z[k][:NX], u[k])
            g.append(z[k + 1] - ca.vertcat(x_next, u[k]))
            lbg += [0.0] * NZ
            ubg += [0.0] * NZ
            if k == 0:
                g.append(z[0] - p_z0)
                lbg += [0.0] * NZ
                ubg += [0.0] * NZ
            g.append(u[k] - z[k][NX:])
            lbg += [-r for r in rate_bound]
            ubg += rate_bound
            lx = self.stage_leader[k](lx, lu)
            dx, dy = lx[0] - z[k + 1][0], lx[1] - z[k + 1][1]
            distance = ca.sqrt(dx * dx + dy * dy + eps * eps)
            outside = _smooth_hinge(_smooth_abs(distance - middle, eps) - half, eps)
            heading = _smooth_abs(2 * ca.sin((lx[2] - z[k + 1][2]) / 2), 0.05)
            step = u[k] - z[k][NX:]
            cost += scale * (weights.ring * outside / d2
                             + weights.heading * flocking.HEADING_WEIGHT * heading / math.pi
                             + weights.roll * u[k][0] ** 2
                             + weights.speed * (u[k][1] - p_leader[4]) ** 2) \
                + weights.roll_rate * step[0] ** 2 / scale \
                + weights.speed_rate * step[1] ** 2 / scale
        w = []
        for k in range(n):
            w += [z[k], u[k]]
        w.append(z[n])
        self.nlp = dict(x=ca.vertcat(*w), p=ca.vertcat(p_z0, p_leader), f=cost,
                        g=ca.vertcat(*g))
        self.n = n
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self.nw = n * (NZ + NU) + NZ
        inf = np.inf
        lo = [-inf] * NZ + [-c.max_roll, c.speed_band[0]]
        hi = [inf] * NZ + [c.max_roll, c.speed_band[1]]
        self.lbx = np.array(lo * n + [-inf] * NZ)
        self.ubx = np.array(hi * n + [inf] * NZ)
        self.leader = leader
        self.follower = follower
        self.stage_w = NZ + NU           # shift of the warm start per decision
        self.stage_g = NZ + NU

    def solver(self, name: str, options: dict | None = None):
        import casadi as ca

        if name == "ipopt":
            opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}
            opts.update(options or {})
            return ca.nlpsol("mpc_ipopt", "ipopt", self.nlp, opts)
        if name == "fatrop":
            equality = [bool(e) for e in self.lbg == self.ubg]
            opts = {"structure_detection": "auto", "equality": equality, "expand": True,
                    "print_time": False,
                    "fatrop": {"print_level": 0, "tol": 1e-6, "mu_init": 1e-3, "max_iter": 100}}
            for key, value in (options or {}).items():
                if key == "fatrop":
                    opts["fatrop"] = {**opts["fatrop"], **value}
                else:
                    opts[key] = value
            return ca.nlpsol("mpc_fatrop", "fatrop", self.nlp, opts)
        if name == "sqp":
            opts = {"qpsol": "qrqp", "print_header": False, "print_iteration": False,
                    "print_time": False, "print_status": False,
                    "qpsol_options": {"print_iter": False, "print_header": False,
                                      "print_info": False, "error_on_fail": False},
                    "hessian_approximation": "exact", "convexify_strategy": "eigen-clip",
                    "max_iter": 20, "tol_pr": 1e-6, "tol_du": 1e-6, "error_on_fail": False}
            opts.update(options or {})
            return ca.nlpsol("mpc_sqp", "sqpmethod", self.nlp, opts)
        raise ValueError(f"solver must be one of {SOLVERS}, got {name!r}")


_PROBLEMS: dict[MPCConfig, _Problem] = {}


def _problem(config: MPCConfig) -> _Problem:
    if config not in _PROBLEMS:
        _PROBLEMS[config] = _Problem(config)
    return _PROBLEMS[config]


class MPCFollower:
    """Nonlinear MPC follower (see the module docstring for the formulation).

    Args:
        config: the formulation and tuning (default ``MPCConfig()``).
        solver: ``"fatrop"`` (default: structure-exploiting interior point), ``"sqp"``
            (sqpmethod + qrqp) or ``"ipopt"`` (the baseline); all warm started.
        solver_options: extra CasADi options for the solver (for fatrop, a ``"fatrop"``
            dict is merged into the defaults).
        weights: cost weights overriding ``config.weights`` (any subset, by name).
        **overrides: ``MPCConfig`` fields overriding ``config`` (``horizon=4``, ``dt=1.0``,
            ``leader_airframe="uav_z"``, ...).

    Raises:
        ValueError: an unknown solver or weight, a horizon < 1.
        TypeError: an override that is no ``MPCConfig`` field.

    Call it on a flocking observation (``state`` (9F,) or (N, 9F)); it returns (2F,) or
    (N, 2F) setpoints. ``config`` is the ``MPCConfig`` in use; ``failures`` counts failed
    solves since construction; ``solve_times`` holds the solver's wall time (s) of every solve
    since ``reset``.
    """

    def __init__(self, config: MPCConfig | None = None, *, solver: str = "fatrop",
                 solver_options: dict | None = None, weights: Mapping[str, float] | None = None,
                 **overrides: Any) -> None:
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        config = replace(config or MPCConfig(), **overrides)
        if weights:
            known = sorted(f.name for f in fields(MPCWeights))
            unknown = set(weights) - set(known)
            if unknown:
                raise ValueError(f"unknown weights {sorted(unknown)}; known: {known}")
            config = replace(config, weights=replace(config.weights, **weights))
        self.config = config
        self.problem = _problem(self.config)
        self.solver_name = solver
        self.solver = self.problem.solver(solver, solver_options)
        self.failures = 0
        self.solves = 0
        self.reset()

    # ------------------------------------------------------------------ interface

    def reset(self) -> None:
        """Forget warm starts, previous commands and solve times (a new episode)."""
        self._warm: list = []       # per (copy, follower): (w, lam_x, lam_g) or None
        self._command: np.ndarray | None = None  # (M, 2) last commanded setpoints
        self._rate: np.ndarray | None = None     # (M,) roll rate estimates
        self._plan: np.ndarray | None = None     # (M, 2) inputs planned for the next decision
        self.solve_times: list[float] = []

    def __call__(self, observation) -> np.ndarray:
        state = np.asarray(observation["state"] if isinstance(observation, dict)
                           or hasattr(observation, "keys") else observation, float)
        single = state.ndim == 1
        blocks = state.reshape(-1, 9) if single else state.reshape(state.shape[0], -1, 9)
        flat = blocks.reshape(-1, 9)
        m = len(flat)
        if self._command is None or len(self._command) != m:
            self._warm = [None] * m
            self._command = np.column_stack([np.clip(flat[:, 3], -self.config.max_roll,
                                                     self.config.max_roll),
                                             np.clip(flat[:, 4], *self.config.speed_band)])
            self._rate = np.zeros(m)
            self._plan = np.full((m, 2), np.nan)
        out = np.empty((m, 2))
        for i in range(m):
            out[i] = self._solve_one(i, flat[i])
        self._command = out.copy()
        return out.reshape(-1) if single else out.reshape(state.shape[0], -1)

    # ------------------------------------------------------------------ internals

    def _safe(self, i: int, obs: np.ndarray) -> np.ndarray:
        c = self.config
        plan = self._plan[i]
        target = plan if np.all(np.isfinite(plan)) else np.array([0.0, obs[6]])
        if not np.all(np.isfinite(target)):
            target = np.array([0.0, 0.5 * sum(c.speed_band)])
        prev = self._command[i]
        step = np.array([c.roll_step, c.speed_step])
        target = np.clip(target, prev - step, prev + step)
        return np.clip(target, [-c.max_roll, c.speed_band[0]], [c.max_roll, c.speed_band[1]])

    def _initial_guess(self, z0: np.ndarray, leader: np.ndarray) -> np.ndarray:
        """Roll the model out holding the previous command (a dynamically feasible guess)."""
        problem = self.problem
        w = np.empty(problem.nw)
        z = z0.copy()
        u = z0[NX:].copy()
        for k in range(problem.n):
            w[k * problem.stage_w:k * problem.stage_w + NZ] = z
            w[k * problem.stage_w + NZ:(k + 1) * problem.stage_w] = u
            z = np.concatenate([np.asarray(problem.stage_follower[k](z[:NX], u)).ravel(), u])
        w[-NZ:] = z
        return w

    def _shift(self, i: int, z0: np.ndarray, leader: np.ndarray):
        warm = self._warm[i]
        if warm is None:
            return self._initial_guess(z0, leader), None, None
        w, lam_x, lam_g = warm
        sw, sg = self.problem.stage_w, self.problem.stage_g
        if self.config.shift_tail or not self.config.tail_stages:
            w = np.concatenate([w[sw:], w[-sw:]])
            lam_x = np.concatenate([lam_x[sw:], lam_x[-sw:]])
        else:
            h = self.config.horizon
            w = np.concatenate([w[sw:(h + 1) * sw], w[h * sw:]])
            lam_x = np.concatenate([lam_x[sw:(h + 1) * sw], lam_x[h * sw:]])
        w[:NZ] = z0
        # g = [gap_0, init, rate_0, gap_1, rate_1, ...]: the new initial-state multiplier is
        # the old first gap's (the costate of the old z_1, now z_0)
        first = 2 * NZ + NU
        if self.problem.n > 1:
            lam_g = np.concatenate([lam_g[first:first + NZ], lam_g[:NZ],
                                    lam_g[first + NZ:first + sg], lam_g[first + sg:],
                                    lam_g[-sg:]])
        return w, lam_x, lam_g

    def _solve_one(self, i: int, obs: np.ndarray) -> np.ndarray:
        c, problem = self.config, self.problem
        prev = self._command[i]
        z0 = np.array([0.0, 0.0, 0.0, obs[3], self._rate[i], obs[4], prev[0], prev[1]])
        leader = np.array([obs[0], obs[1], obs[2], obs[5], obs[6], obs[8]])
        if not (np.all(np.isfinite(z0)) and np.all(np.isfinite(leader))):
            self.failures += 1
            return self._fail(i, obs)
        w0, lam_x0, lam_g0 = self._shift(i, z0, leader)
        args = dict(x0=w0, p=np.concatenate([z0, leader]), lbx=problem.lbx, ubx=problem.ubx,
                    lbg=problem.lbg, ubg=problem.ubg)
        if lam_x0 is not None:
            args.update(lam_x0=lam_x0, lam_g0=lam_g0)
        start = time.perf_counter()
        try:
            sol = self.solver(**args)
            success = bool(self.solver.stats().get("success", False))
        except Exception:  # noqa: BLE001 - a solver failure must never end an episode
            sol, success = None, False
        self.solve_times.append(time.perf_counter() - start)
        self.solves += 1
        if sol is not None:
            w = np.asarray(sol["x"]).ravel()
            success = success and bool(np.all(np.isfinite(w)))
        if not success:
            self.failures += 1
            return self._fail(i, obs)
        u0 = w[NZ:NZ + NU]
        lo = np.maximum([-c.max_roll, c.speed_band[0]], prev - [c.roll_step, c.speed_step])
        hi = np.minimum([c.max_roll, c.speed_band[1]], prev + [c.roll_step, c.speed_step])
        u0 = np.clip(u0, lo, hi)  # solver tolerance: the output respects the limits exactly
        self._warm[i] = (w, np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
        self._rate[i] = w[problem.stage_w + 4]
        self._plan[i] = w[problem.stage_w + NZ:problem.stage_w + NZ + NU] \
            if problem.n > 1 else u0
        return u0

    def _fail(self, i: int, obs: np.ndarray) -> np.ndarray:
        command = self._safe(i, obs)
        self._warm[i] = None
        self._rate[i] = 0.0
        self._plan[i] = np.nan
        return command


registry.register("mpc", MPCFollower, domain="flocking",
                  summary="nonlinear MPC over the reduced model (CasADi)")
