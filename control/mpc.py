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
  interval and RK4 for the kinematics driven by them, one step per decision: 0.2 m worst position
  error over a 5 s horizon against a fine integration, where plain RK4 with one 0.5 s step is
  unstable on the UAV's 6 rad/s roll mode (hundreds of metres).
* **Coarse tail.** After the ``horizon`` decisions, ``tail_stages`` (default 4) stages of
  ``tail_dt`` (default 2 s) each, one RK4 step (roll and speed still exact; 2-5 m position
  error over the 8 s tail), cost weighted and rate limits scaled by ``tail_dt / dt``: a 12 s
  horizon. With the 4 s horizon alone a leader 150+ m away barely changes the cost and the
  solver sat in a local optimum (full roll at minimum speed) while the leader flew away
  (heading30 seed 5: -7.3 mean reward); the tail makes closing in pay.
* **Limits.** Input bounds = the task's action bounds (roll +-30 deg, speed in the UAV_Z band
  19..40 m/s); rate limits |u_k - u_{k-1}| <= (``roll_step``, ``speed_step``) per decision,
  u_{-1} the previously commanded setpoint.
* **Cost** (matches the task's reward, summed over the predicted decisions 1..N): the distance
  outside the ring [d1, d2] over d2, smoothed (hyperbolic abs and hinge, ``smoothing`` metres),
  plus 0.1 |heading difference| / pi (smoothed as 2 |sin(diff / 2)|, periodic), plus small
  effort (roll setpoint^2) and rate (setpoint changes^2) terms. Weights in ``DEFAULT_WEIGHTS``.
* **Solver.** Default ``"fatrop"``: CasADi's interface to fatrop, an interior-point solver that
  exploits the optimal-control (stage-wise) structure with a Riccati recursion, exact Hessian,
  tolerance 1e-6, initial barrier 1e-3, at most 100 iterations, warm started from the previous
  solution shifted one decision (the fine stages; the coarse tail's guess is kept in place,
  which halves the iterations against shifting it). ``"sqp"`` (``sqpmethod`` + ``qrqp``, exact Hessian with
  eigenvalue clipping, primal-dual warm start) is the alternative; ``"ipopt"`` is the plain
  IPOPT baseline of the same NLP. Measured numbers: ``docs/mpc.md``.
* **Robustness.** A failed solve (not converged, an exception, a non-finite output) counts in
  ``failures`` and commands a safe setpoint: the previous solution's input planned for this
  decision if there is one, else roll 0 at the leader's speed, clipped to the input and rate
  limits. ``__call__`` never raises on a solver failure.

``bench_mpc`` / ``format_bench`` time the MPC against the IPOPT baseline on a recorded episode.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from control import reduced
from hut_mj.suite import flocking

GRAVITY = reduced.GRAVITY
NX = 6   # reduced state
NZ = 8   # stage state: reduced state + previous setpoint (roll, speed)
NU = 2   # (roll setpoint, speed setpoint)
NL = 6   # leader broadcast: forward, left, heading difference, roll, speed, roll setpoint

#: cost weights (reward units per predicted decision): ``ring`` and ``heading`` scale the
#: task's two reward terms; ``roll`` penalises roll setpoint^2 (rad^2), ``roll_rate`` and
#: ``speed_rate`` the setpoint changes^2 per decision (rad^2, (m/s)^2), ``speed`` the speed
#: setpoint's distance to the leader's speed^2 ((m/s)^2)
DEFAULT_WEIGHTS = dict(ring=1.0, heading=1.0, roll=0.01, roll_rate=0.02, speed=1e-4,
                       speed_rate=2e-3)
SOLVERS = ("fatrop", "sqp", "ipopt")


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


@dataclass(frozen=True)
class _Config:
    horizon: int
    dt: float
    weights: tuple
    roll_step: float
    speed_step: float
    max_roll: float
    speed_band: tuple
    ring: tuple
    smoothing: float
    airframe: str
    leader_airframe: str
    tail_stages: int = 4
    tail_dt: float = 2.0

    @property
    def stage_dts(self) -> tuple:
        return (self.dt,) * self.horizon + (self.tail_dt,) * self.tail_stages


class _Problem:
    """The multiple-shooting NLP of one config (symbolic, solver-independent)."""

    def __init__(self, c: _Config):
        import casadi as ca

        self.config = c
        weights = dict(c.weights)
        dts = c.stage_dts
        n = len(dts)
        follower = exact_step(reduced.load_params(c.airframe), c.dt)
        leader = exact_step(reduced.load_params(c.leader_airframe), c.dt)
        steps = {c.dt: (follower, leader)}
        for length in set(dts) - {c.dt}:
            sub = TAIL_SUBSTEPS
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
            cost += scale * (weights["ring"] * outside / d2
                             + weights["heading"] * flocking.HEADING_WEIGHT * heading / math.pi
                             + weights["roll"] * u[k][0] ** 2
                             + weights["speed"] * (u[k][1] - p_leader[4]) ** 2) \
                + weights["roll_rate"] * step[0] ** 2 / scale \
                + weights["speed_rate"] * step[1] ** 2 / scale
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


#: RK4 sub-steps of a coarse tail stage's kinematics (roll and speed are exact anyway)
TAIL_SUBSTEPS = 1
#: shift the warm start's tail (False: keep its coarse stages where they were)
SHIFT_TAIL = False

_PROBLEMS: dict = {}


def _problem(config: _Config) -> _Problem:
    if config not in _PROBLEMS:
        _PROBLEMS[config] = _Problem(config)
    return _PROBLEMS[config]


class MPCFollower:
    """Nonlinear MPC follower (see the module docstring for the formulation).

    Args:
        horizon: predicted decisions (default 8, 4 s at ``dt`` = 0.5 s).
        tail_stages: coarse stages after them (default 4), each ``tail_dt`` long (default
            2 s) with its setpoint held, cost weighted and rate limits scaled by
            ``tail_dt / dt``: the 12 s horizon that makes a far-away leader pull.
        dt: decision interval of the task (s, default 0.5 = ``flocking.Flocking``'s).
        weights: cost weights overriding ``DEFAULT_WEIGHTS`` (any subset).
        solver: ``"fatrop"`` (default: structure-exploiting interior point), ``"sqp"``
            (sqpmethod + qrqp) or ``"ipopt"`` (the baseline); all warm started.
        solver_options: extra CasADi options for the solver (for fatrop, a ``"fatrop"``
            dict is merged into the defaults).
        roll_step: largest roll setpoint change per decision (rad, default 15 deg).
        speed_step: largest speed setpoint change per decision (m/s, default 3).
        max_roll: roll setpoint bound (rad, default the task's 30 deg).
        speed_band: speed setpoint bounds (m/s, default UAV_Z's 19..40).
        ring: (d1, d2) m (default the task's).
        smoothing: metres over which the ring's corners are rounded (default 2).
        leader_airframe: the reduced model the leader is predicted with (default "mav").

    Call it on a flocking observation (``state`` (9F,) or (N, 9F)); it returns (2F,) or
    (N, 2F) setpoints. ``failures`` counts failed solves since construction; ``solve_times``
    holds the solver's wall time (s) of every solve since ``reset``.
    """

    def __init__(self, horizon: int = 8, dt: float = flocking.Flocking.decision_interval,
                 weights: dict | None = None, solver: str = "fatrop",
                 solver_options: dict | None = None, roll_step: float = math.radians(15),
                 speed_step: float = 3.0, max_roll: float = flocking.MAX_ROLL,
                 speed_band: tuple = (19.0, 40.0), ring: tuple = flocking.RING,
                 smoothing: float = 2.0, leader_airframe: str = "mav",
                 tail_stages: int = 4, tail_dt: float = 2.0):
        if horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon}")
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        merged = dict(DEFAULT_WEIGHTS)
        unknown = set(weights or {}) - set(merged)
        if unknown:
            raise ValueError(f"unknown weights {sorted(unknown)}; known: {sorted(merged)}")
        merged.update(weights or {})
        self.config = _Config(int(horizon), float(dt), tuple(sorted(merged.items())),
                              float(roll_step), float(speed_step), float(max_roll),
                              tuple(float(s) for s in speed_band),
                              tuple(float(r) for r in ring), float(smoothing), "uav_z",
                              leader_airframe, int(tail_stages), float(tail_dt))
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
        if SHIFT_TAIL or not self.config.tail_stages:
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


# ----------------------------------------------------------------------------- benchmark

GOAL_MEDIAN_MS = 2.0
GOAL_P95_MS = 5.0


def _episode(follower, task: str, seed: int, record: list | None = None) -> float:
    """Mean reward of one flocking episode driven by ``follower`` (observations recorded)."""
    from hut_mj import suite

    env = suite.load("flocking", task, task_kwargs={"random": seed})
    follower.reset()
    step, rewards = env.reset(), []
    while not step.last():
        if record is not None:
            record.append(np.array(step.observation["state"], copy=True))
        step = env.step(follower(step.observation))
        rewards.append(step.reward)
    return float(np.mean(rewards))


def _timing(times_s: list, failures: int) -> dict:
    ms = np.asarray(times_s) * 1e3
    return dict(median_ms=float(np.median(ms)), p95_ms=float(np.percentile(ms, 95)),
                max_ms=float(ms.max()), mean_ms=float(ms.mean()), solves=int(len(ms)),
                failures=int(failures))


def bench_mpc(episodes: int = 1, seed: int = 0, task: str = "heading60",
              solvers: tuple = ("fatrop", "ipopt"), horizon: int = 8) -> dict:
    """Solve time per decision of the MPC against the plain IPOPT baseline.

    For each seed (``seed`` .. ``seed + episodes - 1``): one ``flocking/<task>`` episode is
    recorded driven by the first solver's MPC; then every solver re-solves every recorded
    decision's problem in order (fresh follower, its own warm starts), timed around the solver
    call alone; and every solver drives its own episode from the same seed for its reward.
    """
    import platform

    import casadi

    seeds = list(range(seed, seed + episodes))
    recorded: list = []
    for s in seeds:
        observations: list = []
        _episode(MPCFollower(horizon=horizon, solver=solvers[0]), task, s, observations)
        recorded.append(observations)
    rows = {}
    for name in solvers:
        follower = MPCFollower(horizon=horizon, solver=name)
        times, failures, calls = [], 0, []
        for observations in recorded:
            follower.reset()
            before = follower.failures
            for observation in observations:
                start = time.perf_counter()
                follower({"state": observation})
                calls.append(time.perf_counter() - start)
            times += follower.solve_times
            failures += follower.failures - before
        rewards = []
        for s in seeds:
            driver = MPCFollower(horizon=horizon, solver=name)
            rewards.append(_episode(driver, task, s))
        row = _timing(times, failures)
        row["call_median_ms"] = float(np.median(calls) * 1e3)
        row["episode_reward"] = float(np.mean(rewards))
        row["episode_rewards"] = rewards
        rows[name] = row
    fast = rows[solvers[0]]
    config = MPCFollower(horizon=horizon, solver=solvers[0]).config
    result = dict(task=f"flocking/{task}", seeds=seeds, horizon=horizon, dt=0.5,
                  tail_stages=config.tail_stages, tail_dt=config.tail_dt,
                  horizon_s=float(sum(config.stage_dts)),
                  decisions=sum(len(r) for r in recorded), solvers=rows,
                  goal=dict(median_ms=GOAL_MEDIAN_MS, p95_ms=GOAL_P95_MS),
                  meets_goal=bool(fast["median_ms"] <= GOAL_MEDIAN_MS
                                  and fast["p95_ms"] <= GOAL_P95_MS),
                  versions=dict(casadi=casadi.__version__, python=platform.python_version(),
                                machine=platform.machine()))
    if "ipopt" in rows and solvers[0] != "ipopt":
        result["speedup_median"] = rows["ipopt"]["median_ms"] / fast["median_ms"]
        result["reward_vs_ipopt"] = fast["episode_reward"] - rows["ipopt"]["episode_reward"]
    return result


def format_bench(result: dict) -> str:
    """A terminal table of ``bench_mpc``'s result."""
    lines = [f"MPC solve time per decision, {result['task']} seeds {result['seeds']}, "
             f"{result['decisions']} decisions, horizon {result['horizon']} x "
             f"{result['dt']:g} s + {result['tail_stages']} x {result['tail_dt']:g} s "
             f"({result['horizon_s']:g} s)",
             f"{'solver':<8} {'median ms':>9} {'p95 ms':>7} {'max ms':>7} {'call ms':>7} "
             f"{'failures':>8} {'reward':>8}"]
    for name, row in result["solvers"].items():
        lines.append(f"{name:<8} {row['median_ms']:>9.2f} {row['p95_ms']:>7.2f} "
                     f"{row['max_ms']:>7.2f} {row['call_median_ms']:>7.2f} "
                     f"{row['failures']:>8d} {row['episode_reward']:>8.4f}")
    goal = result["goal"]
    lines.append(f"goal: median <= {goal['median_ms']:g} ms, p95 <= {goal['p95_ms']:g} ms: "
                 f"{'met' if result['meets_goal'] else 'NOT met'}"
                 + (f"; {result['speedup_median']:.1f}x faster than IPOPT (median), reward "
                    f"{result['reward_vs_ipopt']:+.1e} vs IPOPT" if "speedup_median" in result
                    else ""))
    lines.append("(solve = the solver call; call = the whole follower call, Python included)")
    return "\n".join(lines)
