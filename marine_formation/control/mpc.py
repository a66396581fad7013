"""Nonlinear model-predictive control of the 3-DOF vessels: the benchmark's classical reference (`mpc`).

Per vessel (the formation is slot tracking, as for ESO + DSC), at each call:

    min   sum_k  |p_k - p_d,k|^2 / P^2 + (psi_k - psi_d,k)^2 / H^2 + |(u, v)_k - (u, v)_d,k|^2 / V^2
                 + (r_k - r_d,k)^2 / R^2 + |tau_k / tau_lim|^2 w_u
                 + |(tau_k - tau_k-1) / tau_lim|^2 w_du   + terminal state terms (x w_terminal)
    s.t.  x_k+1 = RK4(f(x_k, tau_k, d_hat), h)      Fossen's 3-DOF model of the controller's own vessel model
          |tau_k| <= tau_lim,  |tau_k - tau_k-1| <= rate h       (tau_-1: the thrust applied last)

``f`` is :func:`casadi_dynamics`: the same terms as :mod:`marine_formation.dynamics` (``C(nu)`` from
``M``, the damping stack), written in CasADi's symbols; ``tests/test_mpc.py`` pins it to the compiled
plant. The load is a body-frame force ``d_hat`` estimated from the one-step prediction error of the
measured velocity (offset-free MPC; a first-order update of gain ``disturbance_gain`` per new velocity
sample, over the interval between the samples' time tags). Latency: the measured state is taken at its
position's time tag and predicted forward to now with the same model under the thrust applied since (the
MPC keeps the history of the thrust it was told was applied), as DP systems treat time-tagged fixes. The
NLP is built once (multiple shooting, horizon ``horizon`` steps of ``step`` seconds) and solved with
IPOPT, warm-started from the last converged solution. IPOPT's status is checked after every solve: an
iterate it did not report as converged (``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``), or one
that is not finite, is never applied; the command is then the last converged plan's thrust for the current
step (the plan shifted to now), or, before any plan or past its horizon, the thrust applied, held, and
``solver_failures`` counts it (the benchmark records it per episode). CasADi is the ``mpc`` extra, imported
when an MPC is built.
"""

from __future__ import annotations

import math
import time
from collections import deque

import numpy as np

from .. import _checks
from ..extras import require
from ..frames import wrap_angle
from ..sensors import SENSOR_LIMITS
from ..trajectories import Mission, Reference
from .base import Controller


def casadi_dynamics(model):
    """``f(x, tau, d) -> x_dot`` of ``model`` as a CasADi ``Function`` (``x = [n, e, psi, u, v, r]``)."""
    ca = require("casadi", "mpc", "the MPC controller")
    x, tau, d = ca.SX.sym("x", 6), ca.SX.sym("tau", 3), ca.SX.sym("d", 3)
    psi, u, v, r = x[2], x[3], x[4], x[5]
    M, M_inv, Dk = (np.asarray(a) for a in (model.M, model.M_inv, model.damping_stack))
    m23 = 0.5 * (M[1, 2] + M[2, 1])
    c13, c23 = -M[1, 1] * v - m23 * r, M[0, 0] * u  # C(nu) = [[0, 0, c13], [0, 0, c23], [-c13, -c23, 0]]
    nu = ca.vertcat(u, v, r)
    D = Dk[0] + ca.fabs(u) * Dk[1] + ca.fabs(v) * Dk[2] + ca.fabs(r) * Dk[3] + u * u * Dk[4]
    coriolis = ca.vertcat(c13 * r, c23 * r, -c13 * u - c23 * v)
    nu_dot = ca.mtimes(M_inv, tau + d - coriolis - ca.mtimes(D, nu))
    c, s = ca.cos(psi), ca.sin(psi)
    eta_dot = ca.vertcat(c * u - s * v, s * u + c * v, r)
    return ca.Function("f", [x, tau, d], [ca.vertcat(eta_dot, nu_dot)])


def _rk4(ca, f, x, tau, d, h):
    k1 = f(x, tau, d)
    k2 = f(x + 0.5 * h * k1, tau, d)
    k3 = f(x + 0.5 * h * k2, tau, d)
    k4 = f(x + h * k3, tau, d)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


class FormationMPC(Controller):
    """Nonlinear MPC of each vessel's slot (see the module doc), with the shared controller interface.

    It is not a compiled stage: it acts from outside the loop, through :meth:`act` / ``predict``
    on the measurement (``MeasurementObservation``), in force mode.

    Arguments (besides :class:`Controller`'s):
        thrust_limit: [N, N, N m] (default the model's ``tau_max``); thrust_rate_limit: [N/s, N/s, N m/s] or
            None; thrust_time_constant: the thrusters' first-order lag [s] or None (the env options' names). With a lag the delivered thrust is a
            state of the prediction (started from the measured one) and the rate limit bounds its change.
        horizon, step: prediction steps and their length [s] (full scale; Froude-scaled).
        weights: ``(P [m], H [rad], V [m/s], R [rad/s], w_u, w_du, w_terminal)``: error scales (full scale) and
            the weights of thrust, thrust change and the terminal state.
        disturbance_gain: per-call gain of the load estimate (0: no estimate).
        max_iter: IPOPT iterations per solve.
    """

    needs_velocity = True

    def __init__(self, model, mission: Mission, n_envs: int = 1, action_scale=None, thrust_limit=None,
                 thrust_rate_limit=None, thrust_time_constant=None, horizon: int = 15, step: float = 2.0,
                 weights=(1.0, 0.02, 0.2, 0.01, 0.02, 0.2, 5.0), disturbance_gain: float = 0.1, max_iter: int = 30):
        super().__init__(model, mission, n_envs, action_scale)
        ca = require("casadi", "mpc", "the MPC controller")
        self.thrust_limit = self.model.tau_max.copy() if thrust_limit is None else _checks.vector(
            "mpc thrust_limit", thrust_limit, 3, 0.0, strict=True)
        self.thrust_rate_limit = None if thrust_rate_limit is None else _checks.vector(
            "mpc thrust_rate_limit", thrust_rate_limit, 3, 0.0, strict=True)
        self.horizon = _checks.integer("mpc horizon", horizon, 1)
        lam = self.model.froude_scale
        self.step = _checks.positive("mpc step", step) / math.sqrt(lam)
        P, H, V, R, w_u, w_du, w_T = (float(w) for w in _checks.vector("mpc weights", weights, 7, 0.0, strict=True))
        P, V, R = P / lam, V / math.sqrt(lam), R * math.sqrt(lam)
        self.disturbance_gain = _checks.number("mpc disturbance_gain", disturbance_gain, 0.0)
        lag = None if thrust_time_constant is None else _checks.vector("mpc thrust_time_constant",
                                                                        thrust_time_constant, 3, 0.0)
        self.lagged = lag is not None and bool(np.any(lag > 0))
        plant = casadi_dynamics(self.model)
        if self.lagged:  # x = [eta, nu, delivered tau]: the thrusters' lag in the prediction
            xs, us, ds = ca.SX.sym("x", 9), ca.SX.sym("u", 3), ca.SX.sym("d", 3)
            T = ca.DM(np.maximum(lag, 1e-6))
            self._f = ca.Function("f", [xs, us, ds], [ca.vertcat(plant(xs[:6], xs[6:], ds), (us - xs[6:]) / T)])
        else:
            self._f = plant
        nx = 9 if self.lagged else 6
        self._nx = nx
        N, h = self.horizon, self.step
        X, U = ca.SX.sym("X", nx, N + 1), ca.SX.sym("U", 3, N)
        x0, ref, u_prev, d = ca.SX.sym("x0", nx), ca.SX.sym("ref", 6, N + 1), ca.SX.sym("u_prev", 3), ca.SX.sym("d", 3)
        scale = ca.DM(self.thrust_limit)
        state_w = ca.DM([1 / P ** 2, 1 / P ** 2, 1 / H ** 2, 1 / V ** 2, 1 / V ** 2, 1 / R ** 2])
        cost, g, lbg, ubg = 0, [X[:, 0] - x0], [0.0] * nx, [0.0] * nx
        rate_step = None if self.thrust_rate_limit is None else self.thrust_rate_limit * h
        for k in range(N):
            e = X[:6, k + 1] - ref[:, k + 1]
            cost += ca.sum1(state_w * e ** 2) * (w_T if k == N - 1 else 1.0)
            un = U[:, k] / scale
            dun = (U[:, k] - (u_prev if k == 0 else U[:, k - 1])) / scale
            cost += w_u * ca.sumsqr(un) + w_du * ca.sumsqr(dun)
            g.append(X[:, k + 1] - _rk4(ca, self._f, X[:, k], U[:, k], d, h))
            lbg += [0.0] * nx
            ubg += [0.0] * nx
            if rate_step is not None:  # the delivered thrust's change (the command's, without a lag)
                g.append(X[6:, k + 1] - X[6:, k] if self.lagged else U[:, k] - (u_prev if k == 0 else U[:, k - 1]))
                lbg += list(-rate_step)
                ubg += list(rate_step)
        w = ca.vertcat(ca.reshape(X, -1, 1), ca.reshape(U, -1, 1))
        p = ca.vertcat(x0, ca.reshape(ref, -1, 1), u_prev, d)
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": int(max_iter),
                "ipopt.tol": 1e-6, "ipopt.acceptable_tol": 1e-3, "ipopt.warm_start_init_point": "yes"}
        self._solver = ca.nlpsol("mpc", "ipopt", {"x": w, "f": cost, "g": ca.vertcat(*g), "p": p}, opts)
        inf = np.inf
        self._lbw = np.concatenate([np.full(nx * (N + 1), -inf), np.tile(-self.thrust_limit, N)])
        self._ubw = np.concatenate([np.full(nx * (N + 1), inf), np.tile(self.thrust_limit, N)])
        self._lbg, self._ubg = np.array(lbg, dtype=float), np.array(ubg, dtype=float)
        dt_sym = ca.SX.sym("dt")
        xp = ca.SX.sym("xp", 6)
        self._predict_one = ca.Function("predict", [xp, u_prev, d, dt_sym], [_rk4(ca, plant, xp, u_prev, d, dt_sym)])
        n = self.n_envs * self.n_vessels
        self.state = np.zeros((n, 0))
        self._warm = [None] * n
        self._last_x = np.full((n, 6), np.nan)
        self._last_t = np.full(n, np.nan)
        self._d_hat = np.zeros((n, 3))
        #: seconds of every solve so far (the benchmark prints their statistics)
        self.solve_times: list[float] = []
        #: solves IPOPT did not report as converged (the benchmark records them); their command came from
        #: the last converged plan, shifted to now, or held the thrust applied
        self.solver_failures = 0
        self._plans: list[tuple[float, np.ndarray] | None] = [None] * n  # (time, thrust sequence (N, 3))
        self._last_call = np.full(n, np.nan)
        # per row, the thrust applied over the last calls' intervals: (start, end, tau), newest last
        self._applied: list[deque[tuple[float, float, np.ndarray]]] = [deque() for _ in range(n)]
        self._memory = (SENSOR_LIMITS["latency"] + SENSOR_LIMITS["update_period"]) / math.sqrt(lam)

    @property
    def stage(self):
        raise ValueError("the MPC is not a compiled stage of the closed loop: run it through act / predict "
                         "(force mode), not as a residual base controller")

    def reset(self, mask=None) -> None:
        rows = np.repeat(self._mask(mask), self.n_vessels)
        for i in np.flatnonzero(rows):
            self._warm[i] = None
            self._plans[i] = None
        self._last_x[rows] = np.nan
        self._last_t[rows] = np.nan
        self._last_call[rows] = np.nan
        self._d_hat[rows] = 0.0
        for i in np.flatnonzero(rows):
            self._applied[i] = deque()

    def _references(self, t: float, v: int) -> np.ndarray:
        times = t + self.step * np.arange(self.horizon + 1)
        ref: Reference = self.mission.reference(times)
        eta_d, eta_d_dot = ref.eta[:, v], ref.eta_dot[:, v]
        c, s = np.cos(eta_d[:, 2]), np.sin(eta_d[:, 2])
        out = np.empty((self.horizon + 1, 6))
        out[:, :3] = eta_d
        out[:, 3] = c * eta_d_dot[:, 0] + s * eta_d_dot[:, 1]
        out[:, 4] = -s * eta_d_dot[:, 0] + c * eta_d_dot[:, 1]
        out[:, 5] = eta_d_dot[:, 2]
        return out

    def act(self, t, eta, tau_applied, reference: Reference | None = None, nu=None, eta_t=None,
            nu_t=None) -> np.ndarray:
        """``tau (n_envs, n_vessels, 3)`` from the measurement at ``t (n_envs,)`` (``reference`` is not used: the
        MPC reads the mission over its horizon); ``eta_t, nu_t``: the measurements' time tags (default ``t``)."""
        if nu is None:
            raise ValueError("FormationMPC needs the measured velocity nu")
        n = self.n_envs * self.n_vessels
        t = np.broadcast_to(np.asarray(t, dtype=np.float64).reshape(-1), (self.n_envs,))
        eta, nu = np.asarray(eta, dtype=np.float64).reshape(n, 3), np.asarray(nu, dtype=np.float64).reshape(n, 3)
        eta_t, nu_t = self._tag_rows(t, eta_t, nu_t)
        tau_applied = np.asarray(tau_applied, dtype=np.float64).reshape(n, 3)
        out = np.empty((n, 3))
        N = self.horizon
        for i in range(n):
            e, v = divmod(i, self.n_vessels)
            ti = float(t[e])
            ref = self._references(ti, v)
            self._remember_applied(i, ti, tau_applied[i])
            x = np.concatenate([eta[i], nu[i]])
            x[2] = ref[0, 2] + wrap_angle(x[2] - ref[0, 2])  # the measured heading next to the continuous reference
            self._update_disturbance(i, float(nu_t[i, 0]), x)
            x = self._propagate(i, x, float(min(eta_t[i, 0], eta_t[i, 1])), ti)  # the sample's tag -> now
            if self.lagged:
                x = np.concatenate([x, tau_applied[i]])
            params = np.concatenate([x, ref.T.reshape(-1, order="F"), tau_applied[i], self._d_hat[i]])
            if self._warm[i] is None:
                x_guess = np.tile(x, N + 1)
                w0 = np.concatenate([x_guess, np.tile(np.clip(tau_applied[i], -self.thrust_limit, self.thrust_limit), N)])
                lam_g0 = None
            else:
                w0, lam_g0 = self._warm[i]
            start = time.perf_counter()
            kw = {} if lam_g0 is None else {"lam_g0": lam_g0}
            sol = self._solver(x0=w0, p=params, lbx=self._lbw, ubx=self._ubw, lbg=self._lbg, ubg=self._ubg, **kw)
            self.solve_times.append(time.perf_counter() - start)
            w = np.asarray(sol["x"]).reshape(-1)
            u0 = self._nx * (N + 1)
            if self.converged() and np.all(np.isfinite(w)):
                self._warm[i] = (w, np.asarray(sol["lam_g"]).reshape(-1))
                self._plans[i] = (float(t[e]), w[u0:].reshape(N, 3).copy())
                out[i] = np.clip(w[u0:u0 + 3], -self.thrust_limit, self.thrust_limit)
            else:  # never apply an unconverged iterate, nor warm-start from one
                self.solver_failures += 1
                out[i] = self._fallback(i, float(t[e]), tau_applied[i])
        return out.reshape(self.shape)

    def converged(self) -> bool:
        """Whether the last solve converged: IPOPT's ``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``."""
        stats = self._solver.stats()
        return bool(stats.get("success")) or stats.get("return_status") == "Solved_To_Acceptable_Level"

    def _fallback(self, i: int, t: float, tau_applied: np.ndarray) -> np.ndarray:
        """The command when a solve failed: the last converged plan's thrust for the step ``t`` falls in (the plan
        shifted to now), or, past its horizon or before any, the thrust applied, held (within the limits)."""
        plan = self._plans[i]
        if plan is not None:
            k = int((t - plan[0]) // self.step)
            if 0 <= k < self.horizon:
                return np.clip(plan[1][k], -self.thrust_limit, self.thrust_limit)
        return np.clip(tau_applied, -self.thrust_limit, self.thrust_limit)

    def _remember_applied(self, i: int, t: float, tau: np.ndarray) -> None:
        """Log the thrust applied since the last call (the interval up to ``t``); keep what the oldest sample a
        sensor delivers needs (its latency plus a held update: :data:`~marine_formation.sensors.SENSOR_LIMITS`)."""
        log = self._applied[i]
        start = self._last_call[i]
        if np.isfinite(start) and t > start:
            log.append((float(start), t, tau.copy()))
            while log[0][1] < t - self._memory:
                log.popleft()
        self._last_call[i] = t

    def _propagate(self, i: int, x: np.ndarray, t_from: float, t_to: float) -> np.ndarray:
        """``x`` at ``t_from`` predicted to ``t_to`` by the model under the logged thrust (one RK4 step per logged
        interval, the intervals being contiguous; before the log starts, its first thrust)."""
        log = self._applied[i]
        if not log or t_to - t_from <= 1e-12:
            return x
        now = t_from
        for start, end, tau in log:
            b = min(end, t_to)
            if b > now:
                x = np.asarray(self._predict_one(x, tau, self._d_hat[i], b - now)).reshape(-1)
                now = b
        return x

    def _update_disturbance(self, i: int, tag: float, x: np.ndarray) -> None:
        """The load estimate from the velocity the model predicted between two velocity samples (their time tags)
        and the one measured; a held or dropped sample (the same tag) leaves it unchanged."""
        last, last_tag = self._last_x[i].copy(), self._last_t[i]
        self._last_x[i], self._last_t[i] = x, tag
        if self.disturbance_gain == 0.0 or not np.isfinite(last_tag) or tag <= last_tag:
            return
        last[2] = x[2] + wrap_angle(last[2] - x[2])
        predicted = self._propagate(i, last, last_tag, tag)
        surprise = self.model.M @ (x[3:] - predicted[3:]) / (tag - last_tag)  # the force explaining the difference
        self._d_hat[i] += self.disturbance_gain * surprise

    def solve_time_summary(self) -> dict[str, float]:
        """Mean, median and 95th percentile [s] of the solves so far."""
        s = np.array(self.solve_times) if self.solve_times else np.zeros(1)
        return {"mean": float(s.mean()), "median": float(np.median(s)), "p95": float(np.percentile(s, 95)),
                "solves": len(self.solve_times)}


__all__ = ["FormationMPC", "casadi_dynamics"]
