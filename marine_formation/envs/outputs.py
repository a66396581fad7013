"""The task's outputs, compiled: observation, reward and episode end of each env, three small kernels.

The tables they implement are the env docstring's (:class:`~marine_formation.envs.parallel.MarineFormationParallelEnv`);
``tests/test_stages.py`` checks each against hand-computed values (``test_observation_table_by_hand``,
``test_reward_and_episode_end_by_hand``).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import INNER, JIT, njit
from ..closed_loop import (BASE, ETA_M, ETA_T, G_DIVERGED, L_CALL, L_GUARD, L_IO, L_REFERENCE, L_STATE, NU_M, NU_T, TAU,
                           run_envs, start_envs)
from ..frames import unrotate, wrap
from ..hazards.outputs import hazard_env
from ..metrics import SATURATION_FRACTION, accumulate
from ..safety import nearest_clearances
from ..trajectories import slot_at


#: Every observation entry is clipped to [-OBS_CLIP, OBS_CLIP] (the spaces' bounds).
OBS_CLIP = 10.0


@njit(**INNER)
def _clip(x, bound):
    if not x == x:  # NaN cannot come from a finite state; never let one through
        return 0.0
    return min(max(x, -bound), bound)


@njit(**INNER)
def observe_env(e, n_vessels, eta_m, nu_m, tau, base, slot, slot_dot, params, extras, fresh, obs):
    """Observation of each vessel of env ``e`` from its measurement (see the env's Observation Space table):

    ``[R^T (p_d - p) / P, wrap(psi_d - psi) / pi, u / U, v / U, r / W, R^T p_d_dot / U, psi_d_dot / W,
    (per neighbour k) R^T ((p_j - p_i) - (p_dj - p_di)) / P and |p_j - p_i| / spacing,
    tau / tau_max, (residual) tau_base / tau_max, (optional) the base's commands of the last ``history``
    decision steps, newest first, (optional) the base ESO's R^T v_hat / U, W and R^T K_hat / a_max,
    (optional) the applied thrust of the last ``thrust_history`` decision steps / tau_max, newest first,
    (optional) t / episode length]``, each clipped to ``[-clip, clip]``.
    ``extras = (ctrl_state, v_hat column or -1, K_hat column, a_max (3,), t (E,), 1 / episode seconds or 0)``.
    The histories are the observation's own previous blocks, shifted: ``fresh`` (the first observation after a
    reset) fills them with the current command or thrust, as if it had held all along.
    """
    neighbours, P, U, W, spacing, bound, action_scale, with_base, history, thrust_history = params
    ctrl_state, c_v, c_k, a_max, t, inv_episode = extras
    r0 = e * n_vessels
    for v in range(n_vessels):
        i = r0 + v
        c, s = math.cos(eta_m[i, 2]), math.sin(eta_m[i, 2])
        o = obs[e, v]
        x, y = unrotate(c, s, slot[v, 0] - eta_m[i, 0], slot[v, 1] - eta_m[i, 1])
        o[0], o[1] = _clip(x / P, bound), _clip(y / P, bound)
        o[2] = wrap(slot[v, 2] - eta_m[i, 2]) / math.pi
        o[3], o[4], o[5] = _clip(nu_m[i, 0] / U, bound), _clip(nu_m[i, 1] / U, bound), _clip(nu_m[i, 2] / W, bound)
        x, y = unrotate(c, s, slot_dot[v, 0], slot_dot[v, 1])
        o[6], o[7], o[8] = _clip(x / U, bound), _clip(y / U, bound), _clip(slot_dot[v, 2] / W, bound)
        k = 9
        for m in range(neighbours.shape[1]):
            w = neighbours[v, m]
            j = r0 + w
            dn, de = eta_m[j, 0] - eta_m[i, 0], eta_m[j, 1] - eta_m[i, 1]
            x, y = unrotate(c, s, dn - (slot[w, 0] - slot[v, 0]), de - (slot[w, 1] - slot[v, 1]))
            o[k], o[k + 1] = _clip(x / P, bound), _clip(y / P, bound)
            o[k + 2] = _clip(math.sqrt(dn * dn + de * de) / spacing, bound)
            k += 3
        last = (o[k], o[k + 1], o[k + 2])  # the thrust the previous observation held (thrust_history's newest)
        for j in range(3):
            o[k + j] = _clip(tau[i, j] / action_scale[j], bound)
        now = k
        k += 3
        if with_base:
            for h in range(history - 1, -1, -1):  # oldest first, so each slot is read before it is written
                for j in range(3):
                    o[k + 3 + 3 * h + j] = o[k + 3 * h + j]
            for j in range(3):
                o[k + j] = _clip(base[i, j] / action_scale[j], bound)
            if fresh:
                for h in range(history):
                    for j in range(3):
                        o[k + 3 + 3 * h + j] = o[k + j]
            k += 3 * (1 + history)
        if c_v >= 0:  # the base observer's velocity and disturbance estimates, in the body frame
            sv = ctrl_state[i]
            x, y = unrotate(c, s, sv[c_v], sv[c_v + 1])
            o[k], o[k + 1], o[k + 2] = _clip(x / U, bound), _clip(y / U, bound), _clip(sv[c_v + 2] / W, bound)
            x, y = unrotate(c, s, sv[c_k], sv[c_k + 1])
            o[k + 3], o[k + 4] = _clip(x / a_max[0], bound), _clip(y / a_max[1], bound)
            o[k + 5] = _clip(sv[c_k + 2] / a_max[2], bound)
            k += 6
        if thrust_history > 0:
            for h in range(thrust_history - 1, 0, -1):
                for j in range(3):
                    o[k + 3 * h + j] = o[k + 3 * (h - 1) + j]
            for j in range(3):
                o[k + j] = o[now + j] if fresh else last[j]
            if fresh:
                for h in range(1, thrust_history):
                    for j in range(3):
                        o[k + 3 * h + j] = o[now + j]
            k += 3 * thrust_history
        if inv_episode > 0.0:
            o[k] = _clip(t[e] * inv_episode, bound)


def thrust_column(n_neighbours: int) -> int:
    """Where a vessel's observation holds the applied thrust (3 entries); in residual mode the base's command
    follows, then its ``observe_base_history`` past commands, newest first."""
    return 9 + 3 * n_neighbours


def observation_params(c, neighbours: np.ndarray, residual: bool, ctrl_state: np.ndarray, layout: dict | None,
                       t: np.ndarray) -> tuple[tuple, int]:
    """``((params, extras), obs_dim)`` of :func:`observe_env` for a resolved config ``c``: the size is counted from
    the blocks the kernel writes (9 own and slot terms, 3 per neighbour, 3 thrust, 3 base command in residual
    mode and 3 per past command of ``observe_base_history``, 6 estimates from the base's state ``layout`` if given, 3
    per past thrust of ``observe_thrust_history``, 1 time)."""
    sc = c.scales
    c_v, c_k = (layout["v_hat"].start, layout["K_hat"].start) if layout is not None else (-1, -1)
    a_max = c.action_scale / np.diag(c.expert_model.M)  # the acceleration of full thrust [m/s^2, rad/s^2]
    extras = (ctrl_state, c_v, c_k, a_max, t, 1.0 / c.episode_seconds if c.observe_time else 0.0)
    history = c.observe_base_history if residual else 0
    params = (neighbours, sc["position"], sc["speed"], sc["yaw_rate"], c.spacing, OBS_CLIP, c.action_scale,
              residual, history, c.observe_thrust_history)
    size = thrust_column(neighbours.shape[1]) + 3 + (3 * (1 + history) if residual else 0) + (
        6 if layout is not None else 0) + 3 * c.observe_thrust_history + (1 if c.observe_time else 0)
    return (params, extras), size


def reward_params(c) -> tuple[tuple, float]:
    """``(params, c_max)`` of :func:`reward_env` for a resolved config ``c``; ``c_max`` is the largest per-second
    cost of a vessel (:func:`cost_rate` at its caps): the reward is ``decision_dt (1 - c / c_max)``."""
    w = c.reward_weights
    weights = np.array([w.position, w.heading, w.effort, w.position_floor / c.model.froude_scale, w.heading_floor,
                        c.max_position_error])
    c_max = float(w.position * np.log1p(c.max_position_error / weights[3])
                  + w.heading * np.log1p(np.pi / w.heading_floor) + w.effort)
    return (weights, c.action_scale, c.team_reward, c.safety_distance, c.decision_dt, c.model.length, c.model.beam,
            1.0 / c_max), c_max


@njit(**INNER)
def cost_rate(e_pos, e_head, effort, params):
    """The per-second cost of one vessel, ``>= 0`` and at most ``FormationTask.max_cost_rate``:
    ``w_pos ln(1 + min(e_p, E_max) / p0) + w_head ln(1 + |e_psi| / psi0) + w_effort min(mean((tau / tau_max)^2), 1)``
    (the effort counts up to full thrust, which an unsaturated residual can exceed)."""
    w_pos, w_head, w_effort, p0, psi0, e_max = params[0], params[1], params[2], params[3], params[4], params[5]
    return (w_pos * math.log1p(min(e_pos, e_max) / p0) + w_head * math.log1p(abs(e_head) / psi0)
            + w_effort * min(effort, 1.0))


@njit(**INNER)
def reward_env(e, n_vessels, eta, tau, slot, params, pos_err, head_err, collided, separation, rew):
    """Errors, hull clearances (:mod:`marine_formation.safety`), collisions and rewards of env ``e`` from the true
    state (see the env's Rewards section): ``r_i = decision_dt * (1 - cost_rate_i / c_max)``, in
    ``[0, decision_dt]`` (the fleet mean if ``team``)."""
    weights, action_scale, team, safety, decision_dt, length, beam, inv_max_rate = params
    r0 = e * n_vessels
    nearest_clearances(eta, r0, n_vessels, length, beam, separation, e)
    for v in range(n_vessels):
        i = r0 + v
        dn, de = eta[i, 0] - slot[v, 0], eta[i, 1] - slot[v, 1]
        pos_err[e, v] = math.sqrt(dn * dn + de * de)
        head_err[e, v] = wrap(eta[i, 2] - slot[v, 2])
        collided[e, v] = separation[e, v] < safety
        effort = 0.0
        for j in range(3):
            x = tau[i, j] / action_scale[j]
            effort += x * x
        rew[e, v] = decision_dt * (1.0 - cost_rate(pos_err[e, v], head_err[e, v], effort / 3.0, weights)
                                   * inv_max_rate)
    if team:
        mean = 0.0
        for v in range(n_vessels):
            mean += rew[e, v]
        mean /= n_vessels
        for v in range(n_vessels):
            rew[e, v] = mean


@njit(**INNER)
def end_env(e, n_vessels, steps, params, pos_err, collided, hazard_hit, diverged, lost, terminated, truncated):
    """Episode end of env ``e``: terminated by divergence, a vessel farther than ``max_position_error`` from
    its slot (``lost``), a collision between vessels or a hazard hit (a grounding or a ship struck); truncated after
    ``max_steps`` decision steps otherwise. A terminated episode forgoes the rewards (all ``>= 0``) of the seconds
    it did not live, so ending early never pays."""
    max_steps, max_position_error = params
    far, hit = False, False
    for v in range(n_vessels):
        far = far or pos_err[e, v] > max_position_error
        hit = hit or collided[e, v] or hazard_hit[e, v]
    lost[e] = far
    terminated[e] = diverged[e] or far or hit
    truncated[e] = steps[e] >= max_steps and not terminated[e]


@njit(**INNER)
def task_outputs(envs, n_vessels, loop, obs_params, reward_params, end_params, episode, hazards, add, steps, out):
    """Observation, reward and episode end of each env in ``envs``; ``loop = (state, io, reference, diverged)``.
    ``episode = (accumulators (N, ACC_DIM), metric parameters)``: with ``add``, the step's sample is added to
    the episode metrics (:func:`marine_formation.metrics.accumulate`); ``hazards``: the record of
    :func:`marine_formation.hazards.outputs.hazard_env` (zero hazards: its loops run zero times)."""
    state, io, ref, diverged = loop
    eta, nu, t, clock = state[0], state[1], state[2], state[3]
    obs, rew, pos_err, head_err, collided, separation, lost, terminated, truncated, meas, label, hazard_hit = out
    acc, (action_scale, settle_after, settle_threshold, near_miss, lf_tau) = episode
    eta_m, nu_m, tau, base, eta_t, nu_t = io[ETA_M], io[NU_M], io[TAU], io[BASE], io[ETA_T], io[NU_T]
    action_scale = obs_params[0][6]
    for k in range(envs.shape[0]):
        e = envs[k]
        slot, slot_dot, _ = slot_at(ref, e, clock[e])
        for i in range(e * n_vessels, (e + 1) * n_vessels):  # what a vessel measures: [t, eta, nu, tau, tags]
            meas[i, 0] = t[e]
            for j in range(3):
                meas[i, 1 + j], meas[i, 4 + j], meas[i, 7 + j] = eta_m[i, j], nu_m[i, j], tau[i, j]
                meas[i, 10 + j], meas[i, 13 + j] = eta_t[i, j], nu_t[i, j]
                label[i, j] = min(max(base[i, j] / action_scale[j], -1.0), 1.0)  # the expert's action label
        observe_env(e, n_vessels, eta_m, nu_m, tau, base, slot, slot_dot, obs_params[0], obs_params[1], not add,
                    obs)
        reward_env(e, n_vessels, eta, tau, slot, reward_params, pos_err, head_err, collided, separation, rew)
        hazard_env(e, n_vessels, t, eta, nu, eta_m, nu_m, slot, slot_dot, hazards, add, obs, pos_err, hazard_hit)
        end_env(e, n_vessels, steps, end_params, pos_err, collided, hazard_hit, diverged, lost, terminated, truncated)
        if add:
            for v in range(n_vessels):
                i = e * n_vessels + v
                effort, saturated = 0.0, False
                for j in range(3):
                    x = tau[i, j] / action_scale[j]
                    effort += x * x
                    saturated = saturated or abs(x) >= SATURATION_FRACTION
                accumulate(acc[i], t[e], pos_err[e, v], eta[i, 0] - slot[v, 0], eta[i, 1] - slot[v, 1],
                           head_err[e, v], effort, saturated, separation[e, v], separation[e, v] < near_miss,
                           collided[e, v], max(abs(tau[i, 0]), abs(tau[i, 1])), abs(tau[i, 2]), settle_after,
                           settle_threshold, lf_tau)


@njit(**JIT)
def task_step(envs, start, outputs, loop):
    """The envs' one compiled entry point. One decision step of each env in ``envs``: the closed loop's periods
    (:func:`run_envs`; ``loop``: its records, :class:`~marine_formation.closed_loop.LoopArgs` as a plain tuple), the
    decision step count, the task's outputs and the episode metrics; or, with ``start``, the first measurement and
    command after a reset (:func:`start_envs`) and the outputs, no metric sample. ``outputs = (obs_params,
    reward_params, end_params, episode, hazards, steps, out)``."""
    obs_params, reward_params, end_params, episode, hazards, steps, out = outputs
    if start:
        start_envs(envs, loop)
    else:
        run_envs(envs, loop)
        for k in range(envs.shape[0]):
            steps[envs[k]] += 1
    task_outputs(envs, loop[L_CALL][4], (loop[L_STATE], loop[L_IO], loop[L_REFERENCE], loop[L_GUARD][G_DIVERGED]),
                 obs_params, reward_params, end_params, episode, hazards, not start, steps, out)

