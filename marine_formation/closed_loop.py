"""The closed loop: one compiled composition of named stages, run by the reproduction runner and every env view.

For each env and each control period of ``control_dt`` seconds (``n_phys`` RK4 steps of ``dt``):

    policy     tau_cmd = g sat(tau_base) + policy_scale * a   a: the action, clipped to [-1, 1]; sat: the limit
    actuate    tau     = actuator(tau_cmd, tau)        saturation, thruster lag, rate limit (actuators.py)
    integrate  RK4 of the plant under tau + tau_d      plant + loads stages (dynamics.py)
    sense      eta_m, nu_m = sensor(eta, nu)           sensors.py (with their time tags eta_t, nu_t)
    guard      not finite or too fast: the whole call is undone for that env and it is flagged diverged
    control    tau_base = controller(measurement, tau, slots at the next instant)   control/stage.py

and after the call's periods the loads' Gauss-Markov channels advance over its duration
(disturbances.py). Force mode is the loop with the empty controller (``tau_base = 0``) and
``policy_scale = tau_max`` (the config's ``action_scale``: the thrust limit); residual mode is the same loop with a
base controller and ``policy_scale = kappa tau_max``: a wrapper around *any* controller, with no flag in the kernels. The base gain ``g``
is 1, or 0 for a *shadow* controller: it runs on the measurements and the thrust the agent applies, and its
command is only reported (force mode's expert labels, for imitation learning and DAgger).

Every stage is a record of arrays (plain tuples, built once and reused: their arrays are
updated in place) and the kernel is compiled once per controller type (its params' type
selects the stage at compile time) and cached on disk.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numba
import numpy as np

from ._jit import INNER, JIT, njit
from .actuators import Actuator, actuate
from .control.base import Controller
from .control.stage import NoControlParams, control_env
from .disturbances import advance_loads_env
from .dynamics import environmental_load, rk4_row
from .noise import NoiseBlocks
from .sensors import NOISE_DIM, Sensor, sense, start_sensor
from .sim import Simulator, state_ok
from .trajectories import Mission, ReferenceTable, slot_at

# The loop's input/output arrays, one (N, 3) plane each of ``io (8, N, 3)``: thrust applied over the last period,
# the base command for the next period, the base command of the last period, the measured
# eta and nu, the commanded thrust before the actuator, and the time tags [s] of the measured eta and nu.
TAU, BASE, BASE_USED, ETA_M, NU_M, CMD, ETA_T, NU_T = range(8)
IO_PLANES = 8
# Planes of the guard's snapshot of one row: the state, then the io planes it restores.
_ETA, _NU = 0, 1
_SAVED = (TAU, BASE, BASE_USED, ETA_M, NU_M, ETA_T, NU_T)
# Slots of the loop's records (:class:`LoopArgs`, passed to the kernels as one plain tuple) and of the guard record.
(L_CALL, L_PLANT, L_STATE, L_LOADS, L_ACTUATOR, L_SENSOR, L_CONTROLLER, L_POLICY, L_IO, L_REFERENCE, L_GUARD, L_NOISE,
 L_RECORDING) = range(13)
G_MAX_SPEED2, G_DIVERGED, G_SNAP, G_SNAP_CTRL, G_SNAP_T, G_SNAP_CLOCK, G_SNAP_SENSOR = range(7)
# Columns of a recording ``(instants, N, R_CTRL + controller state)``.
R_ETA, R_NU, R_TAU, R_CMD, R_TAU_D, R_CURRENT, R_CTRL = 0, 3, 6, 9, 12, 15, 17


# Not inlined: inlined into the loop, numba 0.68 dropped this function's last writes (clock, t, diverged), found by
# tests/test_reliability.py; inlining the task outputs into the task's step likewise lost the episode-end flags
# (tests/test_envs.py). Plain calls are correct; inlining is kept for small leaf functions only.
@njit(**INNER)
def _restore(r0, n, e, state, io, ctrl_state, sensor_state, guard):
    eta, nu, t, clock = state
    diverged, snap, snap_ctrl = guard[G_DIVERGED], guard[G_SNAP], guard[G_SNAP_CTRL]
    snap_t, snap_clock, snap_sensor = guard[G_SNAP_T], guard[G_SNAP_CLOCK], guard[G_SNAP_SENSOR]
    for i in range(r0, r0 + n):
        for j in range(3):
            eta[i, j], nu[i, j] = snap[i, _ETA, j], snap[i, _NU, j]
            for k in range(len(_SAVED)):
                io[_SAVED[k], i, j] = snap[i, 2 + k, j]
        for j in range(ctrl_state.shape[1]):
            ctrl_state[i, j] = snap_ctrl[i, j]
        for j in range(sensor_state.shape[1]):
            sensor_state[i, j] = snap_sensor[i, j]
    t[e], clock[e] = snap_t[e], snap_clock[e]
    diverged[e] = True


@njit(**INNER)
def _finite_rows(a, r0, n):
    for i in range(r0, r0 + n):
        for j in range(3):
            if not math.isfinite(a[i, j]):
                return False
    return True


@njit(**INNER)
def _control(e, r0, n, state, controller, io, reference):
    """The controller stage at env ``e``'s current instant: ``tau_base`` for the next period."""
    eta, nu, t, clock = state
    ctrl_params, ctrl_state = controller
    measurement = (io[ETA_M], io[NU_M], io[ETA_T], io[NU_T])
    slot, slot_dot, slot_ddot = slot_at(reference, e, clock[e])
    control_env(ctrl_params, ctrl_state, r0, n, t[e], measurement, io[TAU], slot, slot_dot, slot_ddot, io[BASE])
    return _finite_rows(io[BASE], r0, n)


@njit(**INNER)
def start_env(e, n_vessels, state, sensor, controller, io, reference, guard, sensor_normals):
    """After a reset: the first measurement and the controller's first command."""
    eta, nu, t = state[0], state[1], state[2]
    measurement = (io[ETA_M], io[NU_M], io[ETA_T], io[NU_T])
    r0 = e * n_vessels
    for v in range(n_vessels):
        start_sensor(r0 + v, sensor_normals[e, 0, v], t[e], eta, nu, sensor, measurement)
    if not _control(e, r0, n_vessels, state, controller, io, reference):
        for i in range(r0, r0 + n_vessels):
            io[BASE, i, 0] = io[BASE, i, 1] = io[BASE, i, 2] = 0.0
        guard[G_DIVERGED][e] = True


@njit(**INNER)
def run_envs(envs, loop):
    """``n_periods`` control periods of each env in ``envs`` (see the module doc), then the loads' update;
    ``loop``: the records of :class:`LoopArgs`, as a plain tuple.

    ``merge`` periods are integrated as one RK4 call when nothing can change between them
    (no base controller, no sensor noise, no lag or rate limit: ``ClosedLoop`` decides); 1 otherwise.
    The envs are the loop's innermost unit of work and are independent of one another.
    """
    (call, plant, state, loads, actuator, sensor, controller, policy, io, reference, guard, noise,
     recording) = loop
    n_periods, merge, n_phys, dt, n_vessels = call
    eta, nu, t, clock = state
    field, gm = loads
    load_normals, sensor_normals = noise
    ctrl_state, sensor_state = controller[1], sensor[1]
    policy_scale, actions, clipped, base_gain = policy
    g = base_gain[0]
    tau, base, base_used, eta_m, nu_m, cmd = io[TAU], io[BASE], io[BASE_USED], io[ETA_M], io[NU_M], io[CMD]
    measurement = (eta_m, nu_m, io[ETA_T], io[NU_T])
    max_speed2, snap, snap_ctrl = guard[G_MAX_SPEED2], guard[G_SNAP], guard[G_SNAP_CTRL]
    snap_t, snap_clock, snap_sensor = guard[G_SNAP_T], guard[G_SNAP_CLOCK], guard[G_SNAP_SENSOR]
    control_dt = dt * n_phys
    for k in range(envs.shape[0]):
        e = envs[k]
        r0 = e * n_vessels
        for i in range(r0, r0 + n_vessels):
            flag = False  # the policy stage: actions clipped to [-1, 1], clipping reported
            for j in range(3):
                x = actions[i, j]
                if x > 1.0 or x < -1.0:
                    flag = True
                    actions[i, j] = min(max(x, -1.0), 1.0)
            clipped[i] = flag
            for j in range(3):  # the guard's snapshot, restored by _restore if the call diverges
                snap[i, _ETA, j], snap[i, _NU, j] = eta[i, j], nu[i, j]
                for s in range(len(_SAVED)):
                    snap[i, 2 + s, j] = io[_SAVED[s], i, j]
            for j in range(ctrl_state.shape[1]):
                snap_ctrl[i, j] = ctrl_state[i, j]
            for j in range(sensor_state.shape[1]):
                snap_sensor[i, j] = sensor_state[i, j]
        snap_t[e], snap_clock[e] = t[e], clock[e]
        ok = True
        for p in range(n_periods // merge):
            for i in range(r0, r0 + n_vessels):
                for j in range(3):  # the residual acts on what the actuator can deliver of the base command
                    limit = actuator[0, j]
                    cmd[i, j] = g * min(max(base[i, j], -limit), limit) + policy_scale[j] * actions[i, j]
                    tau[i, j] = actuate(cmd[i, j], tau[i, j], j, actuator)
                    base_used[i, j] = base[i, j]
            q = clock[e]
            if q < recording.shape[0]:
                _record(q, e, r0, n_vessels, state, field, io, ctrl_state, recording)
            for i in range(r0, r0 + n_vessels):
                rk4_row(i, eta, nu, tau, t[e], dt, n_phys * merge, plant, field)
            clock[e] = q + merge
            t[e] = clock[e] * control_dt
            for v in range(n_vessels):
                sense(r0 + v, sensor_normals[e, p, v], clock[e], eta, nu, sensor, measurement)
            ok = (state_ok(r0, n_vessels, eta, nu, max_speed2) and _finite_rows(eta_m, r0, n_vessels)
                  and _finite_rows(nu_m, r0, n_vessels)
                  and _control(e, r0, n_vessels, state, controller, io, reference))
            if not ok:
                _restore(r0, n_vessels, e, state, io, ctrl_state, sensor_state, guard)
                break
        if ok and gm[6].shape[0] > 0:
            advance_loads_env(e, n_vessels, n_periods * control_dt, load_normals, gm, field)


@njit(**INNER)
def _record(q, e, r0, n, state, field, io, ctrl_state, rec):
    eta, nu, t = state[0], state[1], state[2]
    fcur = field[5]
    for i in range(r0, r0 + n):
        row = rec[q, i]
        c, s = math.cos(eta[i, 2]), math.sin(eta[i, 2])
        row[R_TAU_D], row[R_TAU_D + 1], row[R_TAU_D + 2] = environmental_load(i, t[e], c, s, field)
        for j in range(3):
            row[R_ETA + j], row[R_NU + j] = eta[i, j], nu[i, j]
            row[R_TAU + j], row[R_CMD + j] = io[TAU, i, j], io[CMD, i, j]
        row[R_CURRENT], row[R_CURRENT + 1] = fcur[i, 0], fcur[i, 1]
        for j in range(ctrl_state.shape[1]):
            row[R_CTRL + j] = ctrl_state[i, j]


@njit(**INNER)
def start_envs(envs, loop):
    """:func:`start_env` of each env in ``envs`` (``loop``: the records of :func:`run_envs`, most unused)."""
    n_vessels, sensor_normals = loop[L_CALL][4], loop[L_NOISE][1]
    for k in range(envs.shape[0]):
        start_env(envs[k], n_vessels, loop[L_STATE], loop[L_SENSOR], loop[L_CONTROLLER], loop[L_IO],
                  loop[L_REFERENCE], loop[L_GUARD], sensor_normals)


@njit(**JIT)
def loop_call(envs, start, loop):
    """The closed loop's one compiled entry point (the runner's; the envs' is ``envs.outputs.task_step``): start
    ``envs`` after a reset, or run their periods. One entry per controller type compiles (and caches) one
    module; separate entries would each compile and link the shared stages again."""
    if start:
        start_envs(envs, loop)
    else:
        run_envs(envs, loop)


#: Batches at least this large are split over threads (below it, handing work to threads costs more than it saves).
THREADED_MIN_ENVS = 128  # measured: 64 envs ran 8 % slower on 2 threads, 256 envs 1.5x faster
_POOL: ThreadPoolExecutor | None = None


def n_threads() -> int:
    """Threads for large batches: numba's thread count (``NUMBA_NUM_THREADS``, by default the CPU count)."""
    return max(1, int(numba.config.NUMBA_NUM_THREADS or os.cpu_count() or 1))


def run_split(kernel, envs: np.ndarray, threaded: bool, *args) -> None:
    """``kernel(envs, *args)``, with ``envs`` split over :func:`n_threads` threads when ``threaded``.

    The kernels release the GIL and every env touches only its own rows, so the result is
    bit-identical to one call on one thread.
    """
    global _POOL
    if not threaded:
        kernel(envs, *args)
        return
    n = n_threads()
    if n == 1 or len(envs) < 2:
        kernel(envs, *args)
        return
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=n, thread_name_prefix="marine_formation")
    for f in [_POOL.submit(kernel, chunk, *args) for chunk in np.array_split(envs, n)]:
        f.result()


class LoopArgs(NamedTuple):
    """The records a call of the loop's kernels takes after ``envs`` (each a plain tuple of arrays, or an array),
    in the order of the ``L_*`` slots; the kernels get them as one plain tuple (:meth:`kernel_tuple`: numba types a
    plain tuple on its fast path, a NamedTuple through Python). Built once and updated in place, except the per-call
    ones."""

    call: tuple  # (n_periods, merge, n_phys, dt, n_vessels) of this call
    plant: tuple  # (M, M_inv, D stack): dynamics.plant_params
    state: tuple  # (eta, nu, t, clock)
    loads: tuple  # (LoadField, Gauss-Markov channels): disturbances
    actuator: np.ndarray  # Actuator.record
    sensor: tuple  # (Sensor.record, sensor state)
    controller: tuple  # (params, state) of the controller stage
    policy: tuple  # (policy_scale, actions, clipped, base_gain)
    io: np.ndarray  # (8, N, 3): planes TAU, BASE, BASE_USED, ETA_M, NU_M, CMD, ETA_T, NU_T
    reference: tuple  # the slot table (trajectories.ReferenceTable.record)
    guard: tuple  # (max speed^2, diverged, snapshots of rows, controller state, t, clock, sensor state)
    noise: tuple  # (load normals (E, V, G), sensor normals (E, periods, V, D)) of this call
    recording: np.ndarray  # (instants, N, R_CTRL + controller state), or empty

    def kernel_tuple(self) -> tuple:
        return tuple(self)


class ClosedLoop:
    """The stages of one closed loop over a simulator's batch, and the calls that run it.

    Arguments:
        sim: the plant and loads (its state is integrated in place).
        mission: leader path and formation (the slots each controller tracks).
        controller: the base controller (its own model and gains), or None for no base (force mode).
        actuator, sensor: the thruster and measurement models.
        control_dt: the controller's period [s], a whole multiple of ``sim.dt``.
        policy_scale: thrust per unit action of the policy stage, ``tau_cmd = g sat(tau_base) + policy_scale a``.
        shadow: the controller runs in shadow (``g = 0``): its command is computed and reported, not applied.
        horizon: control instants of one episode (sizes the shared slot table).
        threads: None (threads for batches of at least ``THREADED_MIN_ENVS`` envs), True or False.
    """

    def __init__(self, sim: Simulator, mission: Mission, controller: Controller | None, actuator: Actuator,
                 sensor: Sensor, control_dt: float, policy_scale, horizon: int, threads: bool | None = None,
                 shadow: bool = False):
        from . import _checks

        E, V = sim.n_envs, sim.n_vessels
        N = E * V
        self.sim, self.mission, self.controller = sim, mission, controller
        self.n_envs, self.n_vessels = E, V
        self.n_phys = _checks.rate_ratio("control_dt", control_dt, "physics_dt", sim.dt)
        self.control_dt = self.n_phys * sim.dt
        if controller is not None and (controller.n_envs, controller.n_vessels) != (E, V):
            raise ValueError(f"the controller is built for {controller.n_envs} envs x {controller.n_vessels} "
                             f"vessels, the simulator has {E} x {V}")
        self.ctrl_params, self.ctrl_state = controller.stage if controller is not None else (
            NoControlParams(N), np.zeros((N, 0)))
        self.actuator, self.sensor = actuator, sensor
        self.clock = np.zeros(E, dtype=np.int64)
        self._clock_bound = 0  # >= every env's clock
        self.policy_scale = _checks.vector("policy_scale", policy_scale, 3, 0.0, strict=True)
        if shadow and controller is None:
            raise ValueError("shadow=True needs a controller to run in shadow")
        self.base_gain = np.array([0.0 if shadow else 1.0])
        self.actions = np.zeros((N, 3))
        self.clipped = np.zeros(N, dtype=bool)
        self.io = np.zeros((IO_PLANES, N, 3))  # planes TAU, BASE, BASE_USED, ETA_M, NU_M, CMD, ETA_T, NU_T
        self.diverged = sim.diverged
        self.sensor_state = np.zeros((N, sensor.state_dim(self.control_dt)))
        # (max speed^2, diverged, snapshots of the rows (eta, nu, the _SAVED io planes), the controller, t, clock,
        # the sensor)
        self.guard = (sim.max_speed ** 2, self.diverged, np.zeros((N, 2 + len(_SAVED), 3)), np.zeros_like(self.ctrl_state),
                      np.zeros(E), np.zeros(E, dtype=np.int64), np.zeros_like(self.sensor_state))
        self.reference = ReferenceTable(mission, self.control_dt, E, horizon)
        self.sensor_noise: dict[int, NoiseBlocks] = {}
        self._no_record = self.new_record(0)
        self._zero_normals: dict[int, np.ndarray] = {}
        self._noisy = sensor.noisy
        self._sensor_dim = 6 if sensor.record(self.control_dt)[6, 0] == 0.0 else NOISE_DIM
        self._zero_load_normals = np.zeros((E, V, sim.disturbance.noise_dim))
        self._all = np.arange(E, dtype=np.int64)
        self.threads = threads
        # nothing changes from period to period: the command is held, so a call's periods are one RK4 call
        self._held = controller is None and sensor.ideal and actuator.thrust_rate_limit is None and \
            actuator.thrust_time_constant is None
        self._records()

    def _records(self) -> None:
        sim = self.sim
        self.state_record = (sim.state.eta, sim.state.nu, sim.state.t, self.clock)
        # plain tuples: numba types a plain tuple of arrays on its fast path, a NamedTuple through Python
        self.loads_record = (tuple(sim.disturbance.field), tuple(sim.disturbance.gm))
        self.actuator_record = self.actuator.record(self.control_dt)
        self.sensor_record = (self.sensor.record(self.control_dt), self.sensor_state)
        self.controller_record = (self.ctrl_params, self.ctrl_state)
        self.policy_record = (self.policy_scale, self.actions, self.clipped, self.base_gain)

    # ------------------------------------------------------------------- views
    @property
    def tau_applied(self) -> np.ndarray:
        """Thrust applied over the last period ``(n_envs * n_vessels, 3)`` [N, N, N m] (the stage's own array)."""
        return self.io[TAU]

    @property
    def tau_base(self) -> np.ndarray:
        """The base controller's command for the next period."""
        return self.io[BASE]

    @property
    def tau_base_used(self) -> np.ndarray:
        """The base command of the last period (combined into the applied thrust unless in shadow)."""
        return self.io[BASE_USED]

    @property
    def eta_m(self) -> np.ndarray:
        return self.io[ETA_M]

    @property
    def nu_m(self) -> np.ndarray:
        return self.io[NU_M]

    @property
    def eta_t(self) -> np.ndarray:
        """The time tags [s] of ``eta_m``: when each channel's sample was taken (``t`` minus its age)."""
        return self.io[ETA_T]

    @property
    def nu_t(self) -> np.ndarray:
        """The time tags [s] of ``nu_m``."""
        return self.io[NU_T]

    # ---------------------------------------------------------------- randomness
    def _sensor_normals(self, periods: int, envs: np.ndarray | None) -> np.ndarray:
        if not self._noisy:
            z = self._zero_normals.get(periods)
            if z is None:
                z = self._zero_normals[periods] = np.zeros((self.n_envs, periods, self.n_vessels, self._sensor_dim))
            return z
        blocks = self.sensor_noise.get(periods)
        if blocks is None:
            blocks = self.sensor_noise[periods] = NoiseBlocks(self.n_envs, (periods, self.n_vessels, self._sensor_dim))
        return blocks.take(self.sim.rngs, envs)

    def _load_normals(self, envs: np.ndarray | None) -> np.ndarray:
        normals = self.sim.load_normals(envs)
        return self._zero_load_normals if normals is None else normals

    # -------------------------------------------------------------------- calls
    def reset(self, envs: np.ndarray, rngs, eta0: np.ndarray, nu0: np.ndarray, start: bool = True) -> None:
        """Reset ``envs`` to ``eta0, nu0 (len(envs), n_vessels, 3)``: loads drawn, controller and actuator
        cleared, then (``start``) the first measurement and first base command; without ``start`` the caller
        makes that call itself with :meth:`start_arguments` (the task, whose entry point adds its outputs)."""
        envs = np.asarray(envs, dtype=np.int64)
        self.sim.reset(envs, rngs=list(rngs), eta=eta0, nu=nu0)
        for blocks in self.sensor_noise.values():
            blocks.reset(envs)
        rows = (envs[:, None] * self.n_vessels + np.arange(self.n_vessels)).reshape(-1)
        for a in self.io:
            a[rows] = 0.0
        self.clipped[rows] = False
        self.clock[envs] = 0
        self._clock_bound = int(self.clock.max())
        if self.controller is not None:
            mask = np.zeros(self.n_envs, dtype=bool)
            mask[envs] = True
            self.controller.reset(mask)
        if start:
            run_split(loop_call, envs, self.threaded(len(envs)), True, self.start_arguments(envs).kernel_tuple())

    def _arguments(self, call: tuple, noise: tuple, recording: np.ndarray) -> LoopArgs:
        return LoopArgs(call, self.sim.plant, self.state_record, self.loads_record, self.actuator_record,
                        self.sensor_record, self.controller_record, self.policy_record, self.io,
                        self.reference.record, self.guard, noise, recording)

    def start_arguments(self, envs: np.ndarray) -> LoopArgs:
        """The records of the call that starts ``envs`` after a reset (their first measurement noise drawn, no load
        noise)."""
        normals = self._sensor_normals(1, None if len(envs) == self.n_envs else envs)
        return self._arguments((1, 1, self.n_phys, self.sim.dt, self.n_vessels), (self._zero_load_normals, normals),
                               self._no_record)

    def arguments(self, n_periods: int, envs: np.ndarray | None = None, record: np.ndarray | None = None) -> LoopArgs:
        """The records of a call of ``n_periods`` periods over ``envs`` (default all): draws this call's normals and
        makes the slots it reads available."""
        run = self._all if envs is None else envs
        # the clocks only grow between resets: check the table only when their bound may pass its end
        self._clock_bound += n_periods
        if self._clock_bound + 1 >= self.reference.length:
            self.reference.ensure(self.clock[run], n_periods + 1)
            self._clock_bound = int(self.clock.max()) + n_periods
        merge = n_periods if self._held and record is None else 1
        return self._arguments((n_periods, merge, self.n_phys, self.sim.dt, self.n_vessels),
                               (self._load_normals(envs), self._sensor_normals(n_periods, envs)),
                               self._no_record if record is None else record)

    def step(self, n_periods: int, envs: np.ndarray | None = None, record: np.ndarray | None = None) -> None:
        """Run ``n_periods`` control periods of ``envs`` (default all) with the actions in ``self.actions``
        (clipped to [-1, 1] on the way in); ``record``: an array from :meth:`new_record`, filled at instants
        ``< len(record)`` (the runner)."""
        run = self._all if envs is None else envs
        run_split(loop_call, run, self.threaded(len(run)), False, self.arguments(n_periods, envs, record).kernel_tuple())

    def threaded(self, n_envs: int) -> bool:
        """Whether a call over ``n_envs`` envs is split over threads."""
        return self.threads if self.threads is not None else n_envs >= THREADED_MIN_ENVS

    def new_record(self, n_instants: int) -> np.ndarray:
        """An empty recording of instants ``0 .. n_instants - 1``, ``(n_instants, N, R_CTRL + state dim)``:
        columns ``R_ETA``, ``R_NU``, ``R_TAU`` (applied), ``R_CMD`` (commanded), ``R_TAU_D`` (load),
        ``R_CURRENT`` (NED current, 2) and the controller's state from ``R_CTRL``."""
        return np.zeros((n_instants, self.n_envs * self.n_vessels, R_CTRL + self.ctrl_state.shape[1]))
