"""The formation task, batched over envs: what every env view (PettingZoo, Gymnasium,
vector, SB3) steps. It composes the simulator, the mission and, in residual mode,
the expert; it adds actions, measurements, observations, rewards and episode ends.

Arrays are ``(n_envs, n_vessels, ...)``; the views only reshape them.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from ..control.base import MEASUREMENT_DIM
from ..control.expert import ESODSC
from ..disturbances import NoiseBlocks
from ..dynamics import wrap_angle
from ..sim import Simulator, check_array
from ..trajectories import Reference
from .config import FormationConfig
from .kernels import control_steps, task_outputs

OBS_CLIP = 10.0


class _KernelArgs(NamedTuple):
    """Fixed arguments of ``control_steps``, in its order (see its signature)."""

    rates: tuple
    actuation: tuple
    noise_std: np.ndarray
    buffers: tuple
    gains: tuple
    periods: int
    zero_noise: np.ndarray


def neighbour_indices(n_vessels: int, n_neighbours: int) -> np.ndarray:
    """``(n_vessels, n_neighbours)``: vessel i's neighbours i+1, i-1, i+2, i-2, ... (mod n)."""
    steps = [s for k in range(1, n_vessels) for s in (k, -k)][:n_neighbours]
    return (np.arange(n_vessels)[:, None] + np.array(steps, dtype=int)[None, :]) % n_vessels


class FormationTask:
    """Batched leader-follower formation task (see :class:`MarineFormationParallelEnv` for the tables)."""

    def __init__(self, config: FormationConfig, n_envs: int = 1):
        self.config = c = config
        self.n_envs, self.n_vessels = int(n_envs), c.n_vessels
        E, V = self.n_envs, self.n_vessels
        self.model, self.mission = c.model, c.mission
        self.sim = Simulator(c.model, E, V, c.physics_dt, c.disturbance)
        self.residual = c.action_mode == "residual"
        self.expert = ESODSC(c.model, c.mission, E, c.expert_gains) if self.residual else None
        self.neighbours = neighbour_indices(V, c.n_neighbours)
        self.obs_dim = 12 + 3 * c.n_neighbours + (3 if self.residual else 0)
        self._scales = c.scales
        self._action_scale = c.action_scale
        self._limit = c.thrust_limit
        self._ref = None
        # tabulated ahead for one episode (at most 8192 control instants, then grown on demand)
        self._ensure_reference(min((c.max_episode_steps + 1) * c.n_control_per_decision, 8192))
        self._noise_std = np.repeat(c.measurement_noise[[0, 0, 1, 2, 2, 3]][None, :], V, axis=0)
        self._noisy = bool(np.any(c.measurement_noise > 0))
        self._meas_noise = NoiseBlocks(E, (V, 6))
        self.steps = np.zeros(E, dtype=np.int64)
        self.tau_applied = np.zeros((E, V, 3))
        self.tau_expert = np.zeros((E, V, 3))  # the expert's command for the next interval
        self.tau_expert_used = np.zeros((E, V, 3))  # the one combined into tau_applied
        self.eta_meas = np.zeros((E, V, 3))
        self.nu_meas = np.zeros((E, V, 3))
        self.terminated = np.zeros(E, dtype=bool)
        self.truncated = np.zeros(E, dtype=bool)
        self.collided = np.zeros((E, V), dtype=bool)
        self.action_clipped = np.zeros((E, V), dtype=bool)
        self.diverged = np.zeros(E, dtype=bool)
        self._kernel_args: _KernelArgs | None = None
        self._all = np.arange(E)
        self._obs = np.zeros((E, V, self.obs_dim), dtype=np.float32)
        self._rew = np.zeros((E, V))
        self._pos_err = np.zeros((E, V))
        self._head_err = np.zeros((E, V))

    # ------------------------------------------------------------------ reference
    def reference(self, control_index: np.ndarray) -> Reference:
        """Slot references ``(n_envs, n_vessels, 3)`` at each env's control step."""
        i = control_index
        return Reference(self._ref.eta[i], self._ref.eta_dot[i], self._ref.eta_ddot[i])

    def slots(self) -> Reference:
        """Each vessel's desired pose ``eta_di`` and its derivatives now, ``(n_envs, n_vessels, 3)``."""
        return self.reference(self._control_index())

    def _control_index(self) -> np.ndarray:
        """Each env's control instant since its reset (its time is ``steps * decision_dt``)."""
        return self.steps * self.config.n_control_per_decision

    def _ensure_reference(self, last_index: int) -> None:
        """Tabulate the slot references at every control instant up to ``last_index``; an env
        stepped past its episode length (allowed, if unusual) grows the table."""
        if self._ref is not None and last_index < self._ref.eta.shape[0]:
            return
        n = max(last_index + 1, 2 * (0 if self._ref is None else self._ref.eta.shape[0]))
        self._ref = self.mission.reference(np.arange(n) * self.config.control_dt)

    # ---------------------------------------------------------------------- reset
    def reset(self, envs: Sequence[int] | None, rngs: Sequence[np.random.Generator], options: dict | None = None):
        """Reset ``envs`` (all if None) with one generator each.

        ``options``: ``{"eta": (n_vessels, 3), "nu": (n_vessels, 3)}`` to start from a
        given state instead of the randomised one. Other keys are ignored, as
        PettingZoo's API test requires.
        """
        c = self.config
        envs = self._all if envs is None else np.asarray(envs, dtype=np.int64)
        V = self.n_vessels
        ref0 = self.mission.reference(0.0)
        eta0 = np.empty((len(envs), V, 3))
        nu0 = np.empty((len(envs), V, 3))
        options = options or {}
        for k, (i, rng) in enumerate(zip(envs, rngs)):
            box = np.array([c.init_position_range, c.init_position_range, c.init_heading_range])
            eta0[k] = ref0.eta + rng.uniform(-1.0, 1.0, size=(V, 3)) * box
            psi = eta0[k, :, 2]
            cs, sn = np.cos(psi), np.sin(psi)
            vd = ref0.eta_dot
            nu0[k, :, 0] = cs * vd[:, 0] + sn * vd[:, 1]
            nu0[k, :, 1] = -sn * vd[:, 0] + cs * vd[:, 1]
            nu0[k, :, 2] = vd[:, 2]
            nu0[k, :, :2] += rng.uniform(-1.0, 1.0, size=(V, 2)) * c.init_speed_range
        if "eta" in options:
            eta0[:] = check_array(options["eta"], (V, 3), "reset option 'eta'")
        if "nu" in options:
            nu0[:] = check_array(options["nu"], (V, 3), "reset option 'nu'")
        self.sim.reset(envs, rngs=list(rngs), eta=eta0, nu=nu0)
        for i in envs:
            self._meas_noise.reset(int(i))
        self.steps[envs] = 0
        self.tau_applied[envs] = 0.0
        self.tau_expert[envs] = 0.0
        self.tau_expert_used[envs] = 0.0
        self.terminated[envs] = False
        self.truncated[envs] = False
        self.collided[envs] = False
        self.action_clipped[envs] = False
        self.diverged[envs] = False
        self._measure(envs)
        if self.expert is not None:
            mask = np.zeros(self.n_envs, dtype=bool)
            mask[envs] = True
            self.expert.reset(mask)
            self._expert_act()  # the expert's first command, shown in the first observation
        self._update_outputs()

    # ----------------------------------------------------------------------- step
    def check_actions(self, actions) -> np.ndarray:
        return check_array(actions, (self.n_envs, self.n_vessels, 3), "actions")

    def step(self, actions, active: np.ndarray | None = None) -> None:
        """Advance every env one decision step with ``actions (n_envs, n_vessels, 3)`` in [-1, 1].

        ``active``: indices of envs that really step (default all); the others are about
        to be reset by the caller, so their randomness must not advance.
        """
        a = self.check_actions(actions).copy()  # clipped to [-1, 1] in place by the kernel
        self._control_periods(a, active)
        self.steps += 1
        self._update_outputs()

    def _control_periods(self, actions: np.ndarray, active) -> None:
        """The decision step's control periods, compiled in one call (``envs.kernels.control_steps``):
        action clipping, (residual) expert, ``tau = sat(base + scale a)``, rate limit, RK4, measurement."""
        c, n = self.config, self.n_envs * self.n_vessels
        if self._kernel_args is None:
            self._kernel_args = self._compiled_arguments()
        k = self._kernel_args
        if self._noisy:
            noise = np.stack([self._meas_noise.take(self.sim.rngs, active)
                              for _ in range(k.periods)]).reshape(k.periods, n, 6)
        else:
            noise = k.zero_noise
        ctrl_index = self._control_index()
        self._ensure_reference(int(ctrl_index.max()) + c.n_control_per_decision + 1)  # the kernel reads up to here

        def run(eta, nu, t, model_args, field):
            M, M_inv, Dk = model_args
            control_steps(*k.rates, t, ctrl_index, self._ref.eta, self._ref.eta_dot, actions.reshape(n, 3),
                          *k.actuation, noise, k.noise_std, eta, nu, *k.buffers, M, M_inv, *k.gains, Dk, *field)

        self.sim.compiled_step(run, c.decision_dt, active)

    def _compiled_arguments(self) -> "_KernelArgs":
        """The arguments of ``control_steps`` that never change, grouped around the ones that do."""
        c, n = self.config, self.n_envs * self.n_vessels
        ex = self.expert if self.expert is not None else ESODSC(c.model, c.mission, self.n_envs)  # unused
        scale = c.residual_gain * self._action_scale if self.residual else self._action_scale
        limit = self._limit if self._limit is not None else np.zeros(3)
        rate = c.thrust_rate_limit * c.control_dt if c.thrust_rate_limit is not None else np.zeros(3)
        flat = lambda x: x.reshape(n, 3)  # views of the task's own arrays
        periods = 1 if (not self.residual and c.thrust_rate_limit is None) else c.n_control_per_decision
        return _KernelArgs(
            rates=(c.n_control_per_decision, c.n_physics_per_control, c.physics_dt),
            actuation=(self.action_clipped.reshape(n), self.residual, scale, limit, self._limit is not None, rate,
                       c.thrust_rate_limit is not None),
            noise_std=self._noise_std[0],
            buffers=(np.zeros(n), flat(self.eta_meas), flat(self.nu_meas), flat(self.tau_applied),
                     flat(self.tau_expert), flat(self.tau_expert_used), np.zeros((n, 3)), np.zeros((n, 3)),
                     np.zeros((n, 3)), ex._state, ex._fresh),
            gains=ex._args[2:], periods=periods, zero_noise=np.zeros((periods, n, 6)),
        )

    def _expert_act(self) -> None:
        ref = self.reference(self._control_index())
        self.tau_expert[:] = self.expert.act(self.sim.t, self.eta_meas, self.tau_applied, ref, nu=self.nu_meas)

    def _measure(self, envs) -> None:
        self.eta_meas[envs] = self.sim.eta[envs]
        self.nu_meas[envs] = self.sim.nu[envs]
        if self._noisy:
            noise = self._meas_noise.take(self.sim.rngs, envs) * self._noise_std
            self.eta_meas[envs] += noise[envs, :, :3]
            self.nu_meas[envs] += noise[envs, :, 3:]

    # ----------------------------------------------------------- views of state
    def _update_outputs(self) -> None:
        """Observations, rewards, errors and collisions of every env, in one compiled pass."""
        c, sc, w = self.config, self._scales, self.config.reward_weights
        idx = self._control_index()
        self._ensure_reference(int(idx.max()))  # compiled code does not check bounds
        task_outputs(
            self.eta_meas, self.nu_meas, self.sim.eta, self._ref.eta, self._ref.eta_dot, idx, self.tau_applied,
            self.tau_expert, self._action_scale, self.neighbours, sc["position"], sc["speed"], sc["yaw_rate"],
            c.spacing, OBS_CLIP,
            w.position, w.heading, w.effort, w.collision, c.team_reward, c.safety_distance, self.residual,
            self.sim.diverged, c.max_position_error, self.steps, c.max_episode_steps,
            self._obs, self._rew, self._pos_err, self._head_err, self.collided, self.diverged, self.terminated,
            self.truncated,
        )

    def errors(self):
        """True position error norm [m] and wrapped heading error [rad] ``(n_envs, n_vessels)``."""
        return self._pos_err, self._head_err

    def observations(self) -> np.ndarray:
        """``(n_envs, n_vessels, obs_dim)`` float32, from measurements (see the env docs); a new array."""
        return self._obs.copy()

    def rewards(self) -> np.ndarray:
        """``(n_envs, n_vessels)`` per-vessel rewards (or the team mean, if configured); a new array."""
        return self._rew.copy()

    def measurements(self) -> np.ndarray:
        """``(n_envs, n_vessels, 10)``: ``[t, eta, nu, tau_applied]`` as a vessel measures them."""
        m = np.empty((self.n_envs, self.n_vessels, MEASUREMENT_DIM))
        m[..., 0] = self.sim.t[:, None]
        m[..., 1:4] = self.eta_meas
        m[..., 4:7] = self.nu_meas
        m[..., 7:10] = self.tau_applied
        return m

    def infos(self) -> dict[str, np.ndarray]:
        info = {
            "tau_applied": self.tau_applied.copy(), "action_clipped": self.action_clipped.copy(),
            "measurement": self.measurements(), "position_error": self._pos_err.copy(),
            "heading_error": self._head_err.copy(),
            "collision": self.collided.any(axis=1), "diverged": self.diverged.copy(),
        }
        if self.residual:
            info["tau_expert"] = self.tau_expert_used.copy()
        return info

    def state(self) -> np.ndarray:
        """Global state for a centralised critic, from the true state, scaled like the observations:
        per vessel the NED slot error ``eta - eta_d`` (heading wrapped), ``nu`` and
        ``tau_applied / tau_max``, then the episode's elapsed fraction; ``(n_envs, 9 n_vessels + 1)``."""
        sc = self._scales
        ref = self._ref.eta[self._control_index()]
        e = self.sim.eta - ref
        parts = [
            e[..., :2] / sc["position"], wrap_angle(e[..., 2:3]) / np.pi,
            self.sim.nu[..., :2] / sc["speed"], self.sim.nu[..., 2:3] / sc["yaw_rate"],
            self.tau_applied / self._action_scale,
        ]
        s = np.concatenate(parts, axis=-1).reshape(self.n_envs, -1)
        t = (self.sim.t / self.config.episode_seconds)[:, None]
        return np.clip(np.concatenate([s, t], axis=1), -OBS_CLIP, OBS_CLIP).astype(np.float32)
