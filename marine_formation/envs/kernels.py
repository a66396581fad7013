"""Compiled task outputs: observations, rewards, errors and collisions in one pass.

The observation layout and reward formula are documented on
:class:`~marine_formation.envs.parallel.MarineFormationParallelEnv`.
"""

from __future__ import annotations

import math

from numba import njit

from ..control.kernels import wrap

_JIT = dict(cache=True, nogil=True, error_model="numpy")


@njit(**_JIT)
def task_outputs(eta_m, nu_m, eta, ref, ref_dot, tau_applied, tau_expert, action_scale, neighbours,
                 pos_scale, speed_scale, yaw_scale, spacing, obs_clip, w_pos, w_head, w_effort, w_collision,
                 team, safety_distance, residual, obs, rew, pos_err, head_err, collided):
    """Fill ``obs (E, V, D)``, ``rew``, ``pos_err``, ``head_err``, ``collided`` (E, V)."""
    E, V = eta.shape[0], eta.shape[1]
    K = neighbours.shape[1]
    for e in range(E):
        for i in range(V):
            # true errors (rewards and episode ends)
            dn = eta[e, i, 0] - ref[e, i, 0]
            de = eta[e, i, 1] - ref[e, i, 1]
            pos_err[e, i] = math.sqrt(dn * dn + de * de)
            head_err[e, i] = wrap(eta[e, i, 2] - ref[e, i, 2])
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
            en = ref[e, i, 0] - eta_m[e, i, 0]
            ee = ref[e, i, 1] - eta_m[e, i, 1]
            o = obs[e, i]
            o[0] = (c * en + s * ee) / pos_scale
            o[1] = (-s * en + c * ee) / pos_scale
            o[2] = wrap(ref[e, i, 2] - eta_m[e, i, 2]) / math.pi
            o[3] = nu_m[e, i, 0] / speed_scale
            o[4] = nu_m[e, i, 1] / speed_scale
            o[5] = nu_m[e, i, 2] / yaw_scale
            o[6] = (c * ref_dot[e, i, 0] + s * ref_dot[e, i, 1]) / speed_scale
            o[7] = (-s * ref_dot[e, i, 0] + c * ref_dot[e, i, 1]) / speed_scale
            o[8] = ref_dot[e, i, 2] / yaw_scale
            p = 9
            for k in range(K):
                j = neighbours[i, k]
                rn = (eta_m[e, j, 0] - eta_m[e, i, 0]) - (ref[e, j, 0] - ref[e, i, 0])
                re = (eta_m[e, j, 1] - eta_m[e, i, 1]) - (ref[e, j, 1] - ref[e, i, 1])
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
