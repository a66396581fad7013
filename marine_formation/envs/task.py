"""The formation task, batched over envs: what every env view (PettingZoo, Gymnasium, vector, SB3) steps.

It builds the closed loop (:mod:`marine_formation.closed_loop`) from the config: the
simulator, the base controller of residual mode (or none in force mode), the actuator
and the sensor; and it adds starts, observations, rewards and episode ends
(:mod:`.outputs`). Arrays are ``(n_envs, n_vessels, ...)``; the views only reshape them.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .. import _checks
from ..actuators import Actuator
from ..closed_loop import ClosedLoop, run_split
from ..control import controller_entry, make_controller
from ..control.base import MEASUREMENT_DIM
from ..frames import ned_to_body, wrap_angle
from ..hazards.world import HAZARD_OBS, HazardWorld
from ..metrics import LOW_FREQUENCY_TAU, episode_summary, new_accumulator, reset_accumulator
from ..safety import nearest_clearance
from ..sim import Simulator
from ..trajectories import Reference
from .config import FormationConfig, ResolvedConfig
from .outputs import OBS_CLIP, observation_params, reward_params, task_step


def neighbour_indices(n_vessels: int, n_neighbours: int, rule: str = "index",
                      offsets: np.ndarray | None = None) -> np.ndarray:
    """``(n_vessels, n_neighbours)``: vessel i's neighbours.

    ``"index"``: i+1, i-1, i+2, i-2, ... (mod n). ``"nearest"``: the vessels whose formation slots (``offsets``'
    x, y) are nearest to i's, ties in the index rule's order. In a large formation index neighbours can sit across
    it (in a 10-vessel wedge vessel 9's are 7 and 9 spacings away, against at most 2 in a line abreast of 3), a
    range no vessel's own sensors would cover and a policy trained on small fleets never saw."""
    steps = [s for k in range(1, n_vessels) for s in (k, -k)][:n_vessels - 1]  # every other vessel once
    order = (np.arange(n_vessels)[:, None] + np.array(steps, dtype=np.int64)[None, :]) % n_vessels
    if rule == "nearest":
        slots = np.asarray(offsets, dtype=float)[:, :2]
        distance = np.linalg.norm(slots[order] - slots[:, None, :], axis=-1)
        order = np.take_along_axis(order, np.argsort(distance, axis=1, kind="stable"), axis=1)
    elif rule != "index":
        raise ValueError(f"neighbour rule must be 'index' or 'nearest', got {rule!r}")
    return order[:, :n_neighbours]


def base_controller(config: ResolvedConfig, n_envs: int):
    """The residual-mode base controller named by ``config.base_controller``, built from ``config.expert_model``."""
    kwargs = {} if controller_entry(config.base_controller).gains is None else {"gains": config.expert_gains}
    return make_controller(config.base_controller, config.expert_model, config.mission, n_envs, **kwargs)


#: what ``reset(options=...)`` takes; "options" is PettingZoo's probe (pettingzoo/test/parallel_test.py and
#: api_test.py call ``reset(seed=0, options={"options": 1})``), accepted and ignored
RESET_OPTIONS = ("eta", "nu", "options")


class FormationTask:
    """Batched leader-follower formation task (see :class:`MarineFormationParallelEnv` for the tables)."""

    def __init__(self, config: FormationConfig, n_envs: int = 1, threads: bool | None = None):
        self.config = config  # the user's options; everything below reads what they resolve to
        self.resolved = c = config.resolved
        self.n_envs, self.n_vessels = _checks.integer("n_envs", n_envs, 1), c.n_vessels
        E, V = self.n_envs, self.n_vessels
        self.model, self.mission = c.model, c.mission
        self.residual = c.action_mode == "residual"
        self.sim = Simulator(c.model, E, V, c.physics_dt, c.disturbance, plant_variation=c.plant_variation)
        # the expert's action labels every step: the residual's base, or force mode's controller in shadow
        self.labelled = self.residual or c.expert_labels
        self.base = base_controller(c, E) if self.labelled else None
        policy_scale = c.residual_gain * c.action_scale if self.residual else c.action_scale
        horizon = (c.max_episode_steps + 1) * c.n_control_per_decision + 1
        self.loop = ClosedLoop(self.sim, c.mission, self.base, Actuator(c.thrust_limit, c.thrust_rate_limit,
                               c.thrust_time_constant), c.sensor, c.control_dt, policy_scale, horizon,
                               threads, shadow=self.labelled and not self.residual)
        self.neighbours = neighbour_indices(V, c.n_neighbours, c.neighbour_rule, c.mission.offsets)
        layout = self.base.state_layout if c.observe_base_estimates else None  # the observer's columns
        self._obs_params, base_dim = observation_params(c, self.neighbours, self.residual, self.loop.ctrl_state,
                                                        layout, self.sim.state.t)
        self.obs_dim = base_dim + HAZARD_OBS * c.observe_hazards  # each vessel's k nearest hazards last
        self._reward_params, self.max_cost_rate = reward_params(c)
        self._end_params = (c.max_episode_steps, c.max_position_error)
        self.steps = np.zeros(E, dtype=np.int64)
        self._obs = np.zeros((E, V, self.obs_dim), dtype=np.float32)
        self._rew = np.zeros((E, V))
        self._pos_err = np.zeros((E, V))
        self._head_err = np.zeros((E, V))
        self.collided = np.zeros((E, V), dtype=bool)
        self.lost = np.zeros(E, dtype=bool)
        self.terminated = np.zeros(E, dtype=bool)
        self.truncated = np.zeros(E, dtype=bool)
        self.separation = np.zeros((E, V))  # to the nearest other vessel [m]
        self._meas = np.zeros((E * V, MEASUREMENT_DIM))
        self._label = np.zeros((E * V, 3), dtype=np.float32)  # the expert's next command as a force-mode action
        self.hazards = HazardWorld(c.hazards, E, c, c.observe_hazards, base_dim)
        self._out = (self._obs, self._rew, self._pos_err, self._head_err, self.collided, self.separation, self.lost,
                     self.terminated, self.truncated, self._meas, self._label, self.hazards.hit)
        self._all = np.arange(E, dtype=np.int64)
        # episode metrics: one accumulator row per vessel (metrics.accumulate), settling window and threshold
        self.episode_acc = new_accumulator(E * V)
        lam = c.model.froude_scale
        self._episode_params = (c.action_scale, c.settle_after, 1.0 / lam, c.near_miss_distance,
                                LOW_FREQUENCY_TAU * math.sqrt(lam))
        self._episode = (self.episode_acc, self._episode_params)
        self._n_ctrl = c.n_control_per_decision
        self._threaded = self.loop.threaded(E)
        self.ready = np.zeros(E, dtype=bool)  # reset at least once
        self._all_ready = False

    # ------------------------------------------------------------------ reference
    def scenario_of(self, env: int) -> str | None:
        """The suite scenario env ``env`` plays (one for the whole batch here; a mixture draws per episode)."""
        return self.resolved.scenario

    def scenarios(self) -> np.ndarray:
        """``(n_envs,)`` the scenario each env plays (:class:`~.mixture.MixtureTask`'s draw; here one for all)."""
        return np.full(self.n_envs, self.resolved.scenario, dtype=object)

    @property
    def diverged(self) -> np.ndarray:
        """``(n_envs,)``: the simulation of the env diverged (non-finite or runaway state) in its last step."""
        return self.sim.diverged

    def slots(self) -> Reference:
        """Each vessel's desired pose ``eta_di`` and its derivatives now, ``(n_envs, n_vessels, 3)``."""
        return self.loop.reference.at(self.loop.clock)

    # ---------------------------------------------------------------------- reset
    def reset(self, envs: Sequence[int] | None, rngs: Sequence[np.random.Generator], options: dict | None = None):
        """Reset ``envs`` (all if None) with one generator each.

        ``options``: ``{"eta": (n_vessels, 3), "nu": (n_vessels, 3)}`` (real numbers) to start from a
        given state instead of the randomised one. Any other key is refused, except ``"options"``: PettingZoo's
        API tests probe ``reset(options={"options": 1})`` to see that options are taken.
        """
        c = self.resolved
        envs = self._all if envs is None else np.asarray(envs, dtype=np.int64)
        V = self.n_vessels
        ref0 = self.mission.reference(0.0)
        eta0 = np.empty((len(envs), V, 3))
        nu0 = np.empty((len(envs), V, 3))
        options = options or {}
        if not isinstance(options, dict):
            raise ValueError(f"reset options must be a dict or None, got {_checks.short(options)}")
        unknown = [k if isinstance(k, str) else repr(k) for k in options if k not in RESET_OPTIONS]
        if unknown:
            raise ValueError(f"unknown reset option(s) {[k[:60] for k in unknown]}; known: "
                             f"{[k for k in RESET_OPTIONS if k != 'options']}")
        box = np.array([c.init_position_range, c.init_position_range, c.init_heading_range])
        for k, rng in enumerate(rngs):
            eta0[k] = self._start_poses(ref0.eta, box, rng)
            nu0[k] = ned_to_body(eta0[k, :, 2], ref0.eta_dot)  # moving with the slot, seen from the vessel
            nu0[k, :, :2] += rng.uniform(-1.0, 1.0, size=(V, 2)) * c.init_speed_range
        if "eta" in options:
            eta0[:] = _checks.finite_array(options["eta"], (V, 3), "reset option 'eta'")
            far = np.hypot(*(eta0[:, :, :2] - ref0.eta[None, :, :2]).transpose(2, 0, 1)).max()
            if far > c.max_position_error:
                raise ValueError(f"reset option 'eta' puts a vessel {far:.4g} m from its slot, beyond "
                                 f"max_position_error ({c.max_position_error:g} m): the episode would be lost at once")
        if "nu" in options:
            nu0[:] = _checks.finite_array(options["nu"], (V, 3), "reset option 'nu'")
            fast = np.hypot(nu0[:, :, 0], nu0[:, :, 1]).max()
            if fast > self.sim.max_speed:
                raise ValueError(f"reset option 'nu' gives a vessel {fast:.4g} m/s, above the simulator's runaway "
                                 f"speed ({self.sim.max_speed:g} m/s)")
        self.loop.reset(envs, rngs, eta0, nu0, start=False)
        rows = (envs[:, None] * V + np.arange(V)).reshape(-1)
        acc_rows = self.episode_acc[rows]
        reset_accumulator(acc_rows)
        self.episode_acc[rows] = acc_rows
        self.steps[envs] = 0
        self.hazards.reset(envs, rngs)
        self.ready[envs] = True
        self._all_ready = bool(self.ready.all())
        self._start(envs)

    def _start_poses(self, slots: np.ndarray, box: np.ndarray, rng: np.random.Generator, tries: int = 100):
        """Slots plus uniform offsets in ``±box``, redrawn until every two hulls start more than
        ``safety_distance`` apart (and never overlap)."""
        V, safety, model = self.n_vessels, max(self.resolved.safety_distance, 0.0), self.model
        for _ in range(tries):
            eta = slots + rng.uniform(-1.0, 1.0, size=(V, 3)) * box
            if V == 1 or nearest_clearance(eta, model.length, model.beam) > safety:
                return eta
        raise ValueError(f"no start with every two hulls more than safety_distance ({safety:.3g} m) apart in {tries} "
                         "draws: "
                         f"init_position_range ({self.resolved.init_position_range:.3g} m) is too large for the "
                         "formation's spacing")

    # ----------------------------------------------------------------------- step
    def check_actions(self, actions) -> np.ndarray:
        return _checks.finite_array(actions, (self.n_envs, self.n_vessels, 3), "actions")

    def step_checked(self, actions: np.ndarray, active: np.ndarray | None = None) -> None:
        """:meth:`step` for a view that has checked the shape: only finiteness is checked here."""
        # one sum (in Python for a few vessels: cheaper than a NumPy reduction); a sum of finite actions may
        # still overflow, and is then checked in full
        total = sum(actions.ravel().tolist()) if actions.size <= 64 else float(actions.sum())
        if not math.isfinite(total):
            self.check_actions(actions)  # raises, naming the first bad entry
        self._step(actions, active)

    def step(self, actions, active: np.ndarray | None = None) -> None:
        """Advance the envs one decision step with ``actions (n_envs, n_vessels, 3)`` in [-1, 1] (clipped).

        ``active``: indices of the envs that step (default all); the others keep their state
        (a vector env resets them right after).
        """
        self._step(self.check_actions(actions), active)

    def _step(self, actions: np.ndarray, active: np.ndarray | None) -> None:
        if not self._all_ready and not (self.ready.all() if active is None else self.ready[active].all()):
            raise RuntimeError("step() called before reset(): reset the env first")
        loop = self.loop
        np.copyto(loop.actions, actions.reshape(-1, 3))
        if active is None:
            run_split(task_step, self._all, self._threaded, False, self._outputs(None),
                      loop.arguments(self._n_ctrl).kernel_tuple())
        else:
            run_split(task_step, active, loop.threaded(len(active)), False, self._outputs(active),
                      loop.arguments(self._n_ctrl, active).kernel_tuple())

    def _outputs(self, envs: np.ndarray | None) -> tuple:
        """The outputs' records of a call over ``envs`` (None: all): the hazards' draw this call's sensor noise."""
        return (self._obs_params, self._reward_params, self._end_params, self._episode,
                self.hazards.record(self.sim.rngs, envs), self.steps, self._out)

    def _start(self, envs: np.ndarray) -> None:
        """The first measurement and command of ``envs`` after a reset, and their outputs (one compiled call)."""
        loop = self.loop
        run_split(task_step, envs, loop.threaded(len(envs)), True,
                  self._outputs(None if len(envs) == self.n_envs else envs), loop.start_arguments(envs).kernel_tuple())

    # ----------------------------------------------------------- views of state
    @property
    def tau_applied(self) -> np.ndarray:
        """``(n_envs, n_vessels, 3)`` thrust applied over the last control period [N, N, N m] (a view)."""
        return self.loop.tau_applied.reshape(self.n_envs, self.n_vessels, 3)

    @property
    def tau_base_used(self) -> np.ndarray:
        """The base controller's command of the last period, combined into ``tau_applied`` unless it runs in
        shadow (a view)."""
        return self.loop.tau_base_used.reshape(self.n_envs, self.n_vessels, 3)

    def expert_actions(self) -> np.ndarray:
        """``(n_envs, n_vessels, 3)``: the base controller's command for the next period as a force-mode action,
        ``clip(tau_base / tau_max, -1, 1)`` (residual mode, or force mode with ``expert_labels``); a new array."""
        return self._label.reshape(self.n_envs, self.n_vessels, 3).copy()  # written by the outputs kernel

    @property
    def action_clipped(self) -> np.ndarray:
        return self.loop.clipped.reshape(self.n_envs, self.n_vessels)

    def episode_metrics(self, env: int) -> dict[str, float]:
        """The episode metrics of env ``env`` so far (``marine_formation.metrics.EPISODE_METRICS``), all finite."""
        V = self.n_vessels
        rows = self.episode_acc[env * V:(env + 1) * V]
        t_last = float(self.sim.state.t[env])
        out = episode_summary(rows, t_last, self.resolved.decision_dt)
        if not self.hazards.empty:
            out.update(self.hazards.summary(env, rows, t_last))
        return out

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
        """``(n_envs, n_vessels, 16)``: ``[t, eta, nu, tau_applied, eta_t, nu_t]`` as a vessel measures them (the last six: the time tags of eta and nu); a new array."""
        return self._meas.reshape(self.n_envs, self.n_vessels, MEASUREMENT_DIM).copy()

    def infos(self) -> dict[str, np.ndarray]:
        info = {
            "tau_applied": self.tau_applied.copy(), "action_clipped": self.action_clipped.copy(),
            "measurement": self.measurements(), "position_error": self._pos_err.copy(),
            "heading_error": self._head_err.copy(), "collision": self.collided.any(axis=1),
            "diverged": self.sim.diverged.copy(), "formation_lost": self.lost.copy(),
        }
        if self.labelled:
            info["tau_expert"] = self.tau_base_used.copy()
            info["expert_action"] = self.expert_actions()
        info.update(self.hazard_infos())
        return info

    def hazard_infos(self) -> dict[str, np.ndarray]:
        """With hazards: ``grounding`` and ``ship_collision`` ``(n_envs,)`` (a vessel grounded or struck a ship at
        this step) and ``hazard_clearance`` ``(n_envs, n_vessels)`` [m] (each vessel's to its nearest hazard);
        without, nothing."""
        if self.hazards.empty:
            return {}
        w = self.hazards
        return {"grounding": w.any_grounded.copy(), "ship_collision": w.any_struck.copy(),
                "hazard_clearance": w.clearance.copy()}

    def state(self) -> np.ndarray:
        """Global state for a centralised critic, from the true state, scaled like the observations:
        per vessel the NED slot error ``eta - eta_d`` (heading wrapped), ``nu`` and
        ``tau_applied / tau_max``, then the episode's elapsed fraction, then every hazard
        (:meth:`HazardWorld.state`, 9 each); ``(n_envs, 9 n_vessels + 1 + 9 hazards)``."""
        sc = self.resolved.scales
        E = self.n_envs
        e = self.sim.eta - self.slots().eta
        nu = self.sim.nu
        parts = [
            e[..., :2] / sc["position"], wrap_angle(e[..., 2:3]) / np.pi,
            nu[..., :2] / sc["speed"], nu[..., 2:3] / sc["yaw_rate"],
            self.tau_applied / self.resolved.action_scale,
        ]
        s = np.concatenate(parts, axis=-1).reshape(E, -1)
        t = (self.sim.state.t / self.resolved.episode_seconds)[:, None]
        slots = self.slots().eta
        hazards = self.hazards.state(slots[..., :2].mean(axis=1))
        out = np.clip(np.concatenate([s, t, hazards], axis=1), -OBS_CLIP, OBS_CLIP)
        return np.nan_to_num(out, nan=0.0).astype(np.float32)
