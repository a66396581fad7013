"""Compiled task outputs: observations, rewards, errors and collisions in one pass.

The observation layout and reward formula are documented on
:class:`~marine_formation.envs.parallel.MarineFormationParallelEnv`.
"""

from __future__ import annotations

import math

from numba import njit

from ..control.kernels import eso_dsc_kernel, wrap
from ..dynamics import rk4_kernel

_JIT = dict(cache=True, nogil=True, error_model="numpy")


@njit(**_JIT)
def task_outputs(eta_m, nu_m, eta, ref_table, ref_dot_table, ctrl_index, tau_applied, tau_expert, action_scale,
                 neighbours, pos_scale, speed_scale, yaw_scale, spacing, obs_clip, w_pos, w_head, w_effort,
                 w_collision, team, safety_distance, residual, sim_diverged, max_position_error, steps, max_steps,
                 obs, rew, pos_err, head_err, collided, diverged, terminated, truncated):
    """Fill ``obs (E, V, D)``, ``rew``, ``pos_err``, ``head_err``, ``collided`` (E, V) and the
    episode ends ``diverged``, ``terminated``, ``truncated`` (E,); the references are rows
    ``ctrl_index (E,)`` of the tables ``(K, V, 3)``."""
    E, V = eta.shape[0], eta.shape[1]
    K = neighbours.shape[1]
    for e in range(E):
        ref = ref_table[ctrl_index[e]]
        ref_dot = ref_dot_table[ctrl_index[e]]
        for i in range(V):
            # true errors (rewards and episode ends)
            dn = eta[e, i, 0] - ref[i, 0]
            de = eta[e, i, 1] - ref[i, 1]
            pos_err[e, i] = math.sqrt(dn * dn + de * de)
            head_err[e, i] = wrap(eta[e, i, 2] - ref[i, 2])
            hit = False
            if safety_distance > 0.0:
                for j in range(V):
                    if j != i:
                        a = eta[e, j, 0] - eta[e, i, 0]
                        b = eta[e, j, 1] - eta[e, i, 1]
                        if a * a + b * b < safety_distance * safety_distance:
                            hit = True
            collided[e, i] = hit
            effort = 0.0
            for k in range(3):
                x = tau_applied[e, i, k] / action_scale[k]
                effort += x * x
            rew[e, i] = -(w_pos * min(pos_err[e, i] / pos_scale, 10.0) + w_head * abs(head_err[e, i]) / math.pi
                          + w_effort * effort / 3.0 + (w_collision if hit else 0.0))
            # observation, from measurements
            c, s = math.cos(eta_m[e, i, 2]), math.sin(eta_m[e, i, 2])
            en = ref[i, 0] - eta_m[e, i, 0]
            ee = ref[i, 1] - eta_m[e, i, 1]
            o = obs[e, i]
            o[0] = (c * en + s * ee) / pos_scale
            o[1] = (-s * en + c * ee) / pos_scale
            o[2] = wrap(ref[i, 2] - eta_m[e, i, 2]) / math.pi
            o[3] = nu_m[e, i, 0] / speed_scale
            o[4] = nu_m[e, i, 1] / speed_scale
            o[5] = nu_m[e, i, 2] / yaw_scale
            o[6] = (c * ref_dot[i, 0] + s * ref_dot[i, 1]) / speed_scale
            o[7] = (-s * ref_dot[i, 0] + c * ref_dot[i, 1]) / speed_scale
            o[8] = ref_dot[i, 2] / yaw_scale
            p = 9
            for k in range(K):
                j = neighbours[i, k]
                rn = (eta_m[e, j, 0] - eta_m[e, i, 0]) - (ref[j, 0] - ref[i, 0])
                re = (eta_m[e, j, 1] - eta_m[e, i, 1]) - (ref[j, 1] - ref[i, 1])
                dn = eta_m[e, j, 0] - eta_m[e, i, 0]
                de = eta_m[e, j, 1] - eta_m[e, i, 1]
                o[p] = (c * rn + s * re) / pos_scale
                o[p + 1] = (-s * rn + c * re) / pos_scale
                o[p + 2] = math.sqrt(dn * dn + de * de) / spacing
                p += 3
            for k in range(3):
                o[p + k] = tau_applied[e, i, k] / action_scale[k]
            if residual:
                for k in range(3):
                    o[p + 3 + k] = tau_expert[e, i, k] / action_scale[k]
            for k in range(o.shape[0]):
                if o[k] > obs_clip:
                    o[k] = obs_clip
                elif o[k] < -obs_clip:
                    o[k] = -obs_clip
        if team:
            mean = 0.0
            for i in range(V):
                mean += rew[e, i]
            mean /= V
            for i in range(V):
                rew[e, i] = mean
        lost, hit = sim_diverged[e], False
        for i in range(V):
            lost = lost or pos_err[e, i] > max_position_error
            hit = hit or collided[e, i]
        diverged[e] = lost
        terminated[e] = lost or hit
        truncated[e] = steps[e] >= max_steps and not terminated[e]


@njit(**_JIT)
def control_steps(n_ctrl, n_phys, dt, t_env, ctrl_index, ref_table, ref_dot_table, actions, clipped, residual, scale,
                  limit, has_limit, rate_step, has_rate, noise, noise_std, eta, nu, t_rows, eta_meas, nu_meas, tau_applied,
                  tau_expert, tau_expert_used, ref_rows, ref_dot_rows, v_meas, expert_state, expert_fresh,
                  M, M_inv, beta, alpha, delta, paper_inner, imex, observer, Lambda1, T, K_D,
                  Dk, fb, fa, fw, fp, fbias, fcur):
    """One decision step of ``n_ctrl`` control periods, in one call.

    Each period: (residual) the expert reads the measurement and the reference at
    its control index; ``tau = sat(base + scale * a)`` (base: the expert's command
    or 0) with ``a`` the action clipped to [-1, 1] (``clipped (N,)`` flags rows that were
    outside), rate-limited; ``n_phys`` RK4 steps; the measurement is the new state
    plus ``noise[period] * noise_std`` (standard normals ``(periods, N, 6)``). With a
    held command (force mode, no rate limit) the periods collapse into one RK4 call
    and one measurement. After the last period the expert computes its next
    command. ``t_env (E,)`` is advanced in place.
    """
    E = t_env.shape[0]
    V = eta.shape[0] // E
    for row in range(eta.shape[0]):
        flag = False
        for j in range(3):
            x = actions[row, j]
            if x > 1.0 or x < -1.0:
                flag = True
                actions[row, j] = min(max(x, -1.0), 1.0)
        clipped[row] = flag
    held = not residual and not has_rate  # the command is the same in every period: one RK4 call
    n_periods = 1 if held else n_ctrl
    n_steps = n_phys * n_ctrl if held else n_phys
    for k in range(n_periods + (1 if residual else 0)):
        if residual and k > 0:
            for e in range(E):
                idx = ctrl_index[e] + k
                for i in range(V):
                    row = e * V + i
                    t_rows[row] = t_env[e]
                    for j in range(3):
                        ref_rows[row, j] = ref_table[idx, i, j]
                        ref_dot_rows[row, j] = ref_dot_table[idx, i, j]
            eso_dsc_kernel(t_rows, eta_meas, v_meas, tau_applied, ref_rows, ref_dot_rows, M, M_inv, beta, alpha,
                           delta, paper_inner, imex, observer, Lambda1, T, K_D, expert_state, expert_fresh,
                           tau_expert)
        if k == n_periods:
            break
        for row in range(eta.shape[0]):
            t_rows[row] = t_env[row // V]
            for j in range(3):
                x = scale[j] * actions[row, j]
                if residual:
                    x += tau_expert[row, j]
                    tau_expert_used[row, j] = tau_expert[row, j]
                if has_limit:
                    x = min(max(x, -limit[j]), limit[j])
                if has_rate:
                    x = min(max(x, tau_applied[row, j] - rate_step[j]), tau_applied[row, j] + rate_step[j])
                tau_applied[row, j] = x
        rk4_kernel(eta, nu, tau_applied, t_rows, dt, n_steps, M, M_inv, Dk, fb, fa, fw, fp, fbias, fcur)
        for e in range(E):
            t_env[e] += dt * n_steps
        for row in range(eta.shape[0]):
            for j in range(3):
                eta_meas[row, j] = eta[row, j] + noise[k, row, j] * noise_std[j]
                nu_meas[row, j] = nu[row, j] + noise[k, row, 3 + j] * noise_std[3 + j]
