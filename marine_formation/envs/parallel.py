"""PettingZoo parallel env: one agent per vessel."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from .. import _checks
from .config import FormationConfig
from .rendering import RenderMixin
from .mixture import make_task
from .task import OBS_CLIP


class MarineFormationParallelEnv(RenderMixin, ParallelEnv):
    """Leader-follower formation of Fossen 3-DOF surface vessels under wind, waves and current.

    ## Description

    ``n_vessels`` fully actuated vessels (default: the Northern Clipper supply
    vessel, L = 76.2 m) must hold their slots ``eta_di = eta_d + R(psi_d) l_i``
    around a virtual leader moving along a path (default: the paper's
    ``n_d = t``, ``e_d = 1000 sin(t/600)``) under environmental loads (default:
    eq. 35 with random amplitude and phase, a Gauss-Markov bias and a current).
    Agents are ``vessel_0 ... vessel_{n-1}``; vessel 0 sits on the leader.

    ## Action Space

    ``Box(-1, 1, (3,), float32)`` per vessel. In ``force`` mode
    ``tau = actuator(tau_max * a)``; in ``residual`` mode
    ``tau = actuator(sat(tau_base) + kappa * tau_max * a)`` with the base controller
    (``base_controller``, default the ESO + DSC expert, built from ``expert_model``)
    run inside the env at ``control_dt`` and reset at every env reset (``a = 0``
    reproduces the base controller; the residual acts on the thrust the actuator can deliver, so any
    ``a != 0`` changes the applied thrust unless the sum is itself beyond the limit). The default
    ``kappa = 0.2`` covers the expert's steady command: over 200-600 s of the default scenario (seeds 0-4,
    ``python experiments/scripts/task_properties.py``) the 95th / 99th percentiles of ``|tau_base| / tau_max`` are
    0.089 / 0.099 in surge, 0.24 / 0.28 in sway and 0.044 / 0.049 in yaw, so the residual can cancel or
    double it (in sway, up to its 90th percentile or so), but cannot take over a transient.
    The actuator saturates at ``thrust_limit`` and
    applies the optional thruster lag and rate limit. Actions outside [-1, 1] are
    clipped and reported in ``info["action_clipped"]``; NaN, missing or extra agents
    raise ValueError; stepping before ``reset()`` raises RuntimeError.

    ## Observation Space

    ``Box(-10, 10, (obs_dim,), float32)`` per vessel, built from *measurements*
    (with noise when configured); ``P = 10 m``, ``U = 2 m/s``, ``W = 0.05 rad/s``
    at full scale (Froude-scaled for model ships):

    | index        | observation                                              | unit / scale |
    |--------------|----------------------------------------------------------|--------------|
    | 0, 1         | slot error ``eta_di - eta`` (n, e) in the vessel's body frame | m / P   |
    | 2            | heading error ``wrap(psi_di - psi)``                      | rad / pi     |
    | 3, 4         | surge, sway velocity ``u, v``                             | m/s / U      |
    | 5            | yaw rate ``r``                                            | rad/s / W    |
    | 6, 7         | slot velocity ``eta_di_dot`` (n, e) in the body frame     | m/s / U      |
    | 8            | slot heading rate                                         | rad/s / W    |
    | 9 + 3k, +1   | neighbour k's relative formation error ``(p_j - p_i) - (p_dj - p_di)``, body frame | m / P |
    | 9 + 3k + 2   | distance to neighbour k                                   | m / spacing  |
    | next 3       | thrust applied over the last step ``tau / tau_max``        | -            |
    | next 3       | (residual mode) the base controller's next command ``tau_base / tau_max`` | - |
    | next 3k      | (``observe_base_history=k``) its commands of the last k decision steps, newest first (a reset fills them with the first) | - |
    | next 6       | (``observe_base_estimates``) the base ESO's ``R^T v_hat`` (n, e; heading rate) and ``R^T K_hat``, its disturbance estimate | m/s / U, rad/s / W; ``/ a_max = tau_max / diag(M)`` |
    | next 3k      | (``observe_thrust_history=k``) the thrust applied over each of the k decision steps before, newest first (a reset fills them with the first) | - |
    | next 1       | (``observe_time``) elapsed fraction of the episode, ``t / (max_episode_steps decision_dt)`` | - |
    | last 15k     | (``observe_hazards=k``) the k nearest hazards by measured clearance, nearest first: valid, body-frame vector and relative velocity, clearance, CPA, TCPA, size, is a ship, the COLREGs class's one-hot (docs/hazards.md) | 1000 m, U, 600 s |

    Neighbours of vessel i are i+1, i-1, i+2, ... (mod n), ``n_neighbours`` of
    them (default 2); with ``neighbour_rule="nearest"`` the vessels of the nearest formation slots. ``obs_dim = 12 + 3 n_neighbours (+ 3 residual) (+ 3k) (+ 6) (+ 3k') (+ 1) (+ 15k'')``. A memoryless policy on
    a stateful base sees what the observer has estimated with ``observe_base_estimates``, and the base command's
    recent course (what a filter on it needs) with ``observe_base_history``, and how the thrusters have
    followed (their rate limits and lags) with ``observe_thrust_history``. ``state()`` gives
    the true global state for centralised critics (with hazards, 9 entries for each of them after the fleet's).

    ## Rewards

    Per vessel and decision step of ``decision_dt`` seconds, ``r_i = decision_dt * (1 - c_i / c_max)``, in
    ``[0, decision_dt]``, with the cost rate (per simulated second, so a return does not depend on the
    decision rate)

    ``c_i = w_pos ln(1 + min(e_p, E_max) / p0) + w_head ln(1 + |e_psi| / psi0) + w_effort min(mean((tau / tau_max)^2), 1)``

    ``RewardWeights(position=1, heading=0.5, effort=1, position_floor=p0=0.005 m, heading_floor=psi0=1e-3 rad)``
    (floors Froude-scaled), ``E_max = max_position_error`` and its bound
    ``c_max = w_pos ln(1 + E_max / p0) + w_head ln(1 + pi / psi0) + w_effort`` (17.2 per second at the
    defaults). The logarithm keeps the reward informative from hundreds of metres down to millimetres;
    the expert earns about 0.41 per step of 0.5 s, a vessel lost 1000 m away about 0.1.

    Ending early never pays, without a penalty step: every reward is ``>= 0``, so a terminated episode
    forgoes the rewards of the seconds it did not live (the convention of Gymnasium's MuJoCo
    ``healthy_reward``). The return is exactly ``R_v2 / c_max + T`` of env v2's (cost plus a penalty of
    ``c_max`` per second left), with ``T`` the nominal episode length, so the two order every pair of
    episodes alike; v2's terminating step was worth about 1e4 ordinary steps, which left PPO's critic
    explaining none of the return's variance (experiments/learning-log.md). With ``team_reward=True`` every vessel
    receives the fleet mean.

    ## Starting State

    Each vessel at its slot at ``t = 0`` plus uniform offsets in ``±init_position_range``
    (default 0.2 × spacing = 20 m) and ``±init_heading_range`` (0.3 rad), moving with the
    slot's velocity plus ``±init_speed_range`` (0.2 m/s); offsets that would put two hulls
    within ``safety_distance`` of each other (or overlapping) are drawn again (an error after 100
    draws), and a formation whose slots' hulls are that close is rejected at construction.
    ``reset(options={"eta": ..., "nu": ...})`` starts from a given state.

    ## Episode End

    * ``terminated`` (all agents): two hulls closer than ``safety_distance`` (clearance between
      the hulls' L x B rectangles, ``marine_formation.safety``; default 0:
      contact), a slot error above ``max_position_error``
      (1000 m, ``info["formation_lost"]``), or a diverged simulation
      (``info["diverged"]``: a state, measurement or base command that is not finite,
      or a speed above 50 m/s; the diverging step is undone, so every output comes
      from the last finite state).
    * ``truncated`` (all agents): ``max_episode_steps`` decision steps (default
      1200 = 600 s) without termination. Never both.

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``n_vessels`` | 3 | number of vessels (>= 1) |
    | ``formation`` | ``"line_abreast"`` | ``line_abreast``, ``column``, ``wedge``, ``diamond``, ``circle`` or offsets ``(n, 3)`` |
    | ``spacing`` | 100 m (Froude-scaled) | distance between slots |
    | ``path`` | ``"paper"`` | ``paper``, ``straight``, ``circle``, ``figure_eight`` (Froude-scaled to the model) or a ``Path`` |
    | ``model`` | ``"northern_clipper"`` | vessel preset name or ``VesselModel`` |
    | ``disturbance`` | ``"default"`` | ``none``, ``paper`` (exact eq. 35), ``default`` or components |
    | ``physics_dt`` / ``control_dt`` / ``decision_dt`` | 0.1 / 0.1 / 0.5 s | RK4 step, controller period, RL step (whole multiples) |
    | ``max_episode_steps`` | 1200 | truncation |
    | ``action_mode`` | ``"force"`` | ``force`` or ``residual`` |
    | ``residual_gain`` | 0.2 | ``kappa`` |
    | ``thrust_limit`` | ``"model"`` | saturation ``[X, Y, N]`` (the model's ``tau_max``) or None |
    | ``thrust_rate_limit`` | None | ``[N/s, N/s, N m/s]`` |
    | ``measurement_noise`` | 0 | white-noise std of ``(position m, heading rad, speed m/s, yaw rate rad/s)`` |
    | ``sensor`` | None | ``perfect``, ``rtk``, ``dgps`` (Froude-scaled), a ``Sensor`` or a dict of its fields: noise, Gauss-Markov bias, update period, latency, dropouts (docs/scenarios.md) |
    | ``thrusters`` | None | response preset ``ideal``, ``dp`` (95 % of full thrust in 15 s) or ``slow`` (in 31 s): fills ``thrust_rate_limit`` and ``thrust_time_constant`` when they are None |
    | ``plant_variation`` | None | ``{"mass": (lo, hi), "damping": (lo, hi)}``: every vessel's ``M`` and damping scaled by factors drawn at each reset (domain randomisation) |
    | ``hazards`` | None | obstacles and traffic ships: a preset of ``marine_formation.hazards.HAZARD_PRESETS`` (Froude-scaled), a ``HazardSpec`` or a dict of its fields (docs/hazards.md); a grounding or a ship collision ends the episode |
    | ``observe_hazards`` | 0 | each vessel's k nearest hazards observed, 15 entries each (docs/hazards.md) |
    | ``scenario`` | None | a name of ``marine_formation.scenario_names()``: its options, under any given explicitly |
    | ``init_position_range``, ``init_heading_range``, ``init_speed_range`` | 0.2 × spacing, 0.3 rad, 0.2 m/s | start randomisation |
    | ``safety_distance`` / ``max_position_error`` | 0 m of hull clearance (``-inf``: no collisions) / 1000 m | episode ends |
    | ``reward_weights`` / ``team_reward`` | see Rewards / False | reward |
    | ``max_episode_steps`` | 1200 | episode length in decision steps; ``gym.make(ID, max_episode_steps=N)`` sets it too |
    | ``n_neighbours`` | min(2, n_vessels - 1) | neighbours observed (at most n_vessels - 1) |
    | ``wind`` | ``"fleet"`` | the mean wind force: one per env's fleet (``fleet``) or one per vessel (``per_vessel``: v4) |
    | ``neighbour_rule`` | ``"index"`` | ``index`` (i+1, i-1, ...) or ``nearest`` (the nearest slots: large formations) |
    | ``base_controller`` | ``"eso_dsc"`` | residual mode's base: a name of ``marine_formation.control.CONTROLLERS`` (the built-ins and any registered: docs/extending.md) |
    | ``expert_gains`` | None (the base's own) | gains of an ESO + DSC base (``default``, ``paper``, ``robust`` or ``ESODSCGains``) |
    | ``expert_model`` | None (the plant's) | the base controller's vessel model: a preset, a ``VesselModel`` or ``{"mass": f, "damping": f}`` factors on the plant's (model mismatch) |
    | ``thrust_time_constant`` | None | first-order thruster lag ``[s, s, s]`` |
    | ``observe_base_estimates`` / ``observe_time`` | False / False | observation options (see the table) |
    | ``observe_base_history`` | 0 | residual mode: the base's commands of the last k decision steps observed (0-32) |
    | ``observe_thrust_history`` | 0 | the thrust applied over the last k decision steps observed (0-32) |
    | ``expert_labels`` | False | force mode: ``base_controller`` runs in shadow and labels every step (see Info) |
    | ``settle_after`` / ``near_miss_distance`` | 100 s / half a hull length of clearance | episode metrics (see Info) |
    | ``render_mode`` | None | ``"human"`` or ``"rgb_array"`` |

    Every number is held to a range at construction, however the config is made (this constructor,
    ``gymnasium.make``, ``FormationConfig(...)``, ``dataclasses.replace``, unpickling), with the option's name and
    bound in the error (full scale, Froude-scaled; the table in docs/scenarios.md, from
    ``marine_formation.envs.config.option_bounds()``): up to 100 vessels, distances and start boxes up to 10 km,
    time steps from 1 ms up to 1 / 10 / 60 s (physics / control / decision), thrust limits and rates from 1e-6 to
    1e8 tau_max (per second), thruster lags of 0 or 1 ms to 600 s, model factors 0.5-2, reward weights up to 1000
    (not all zero), sensor noise up to (100 m, pi rad, 10 m/s, 1 rad/s), latency up to 5 s, update period up to
    60 s and dropout up to 0.99; booleans, strings and complex numbers are refused where a number is meant, whole
    numbers are stored as ``int``, and an option set to something other than its default that has no effect in the
    chosen mode (``expert_model``, ``expert_gains``, ``base_controller``, ``residual_gain`` in force mode without
    ``expert_labels``; ``expert_gains`` over ``pd``; ``expert_labels`` in residual mode) is an error unless a
    scenario set it. A mixture hands every option given explicitly to each member, a default included
    (``scenario="hard,nominal", sensor=None`` plays hard with perfect sensors). ``reset(options=...)`` takes
    ``eta`` and ``nu`` of real numbers and refuses any other key (but PettingZoo's probe ``{"options": 1}``).

    ## Info

    Per agent: ``tau_applied`` [N, N, N m], ``action_clipped``, ``measurement``
    (``[t, eta, nu, tau_applied]``, what a real vessel measures: the expert's
    ``predict`` input), ``position_error`` [m], ``heading_error`` [rad],
    ``collision``, ``diverged``, ``formation_lost``; in residual mode, and in force mode with
    ``expert_labels=True``, ``tau_expert``, the base controller's command over the last control
    interval, and ``expert_action``, its next command as a force-mode action
    ``clip(tau_base / tau_max, -1, 1)``: the label for imitation learning and DAgger. In force mode
    with ``expert_labels`` the base controller runs in *shadow*: on the measurements and the thrust the
    agent applied, its command reported and not applied (its observer follows the agent's trajectory).
    At every episode end, in every view, the episode's physical
    metrics (``marine_formation.metrics.EPISODE_METRICS``; sampled at each decision step,
    "settled" from ``settle_after``, default 100 s): ``formation_rms``, ``formation_max``,
    ``formation_rms_settled``, ``formation_max_settled`` [m], ``formation_rms_lf_settled`` [m] (the
    low-frequency slot error: periods above 25 s full scale, the waves' first-order motion filtered out),
    ``heading_rms`` [rad],
    ``settling_time`` [s] and ``settled``, ``effort``, ``saturation``, ``collisions``,
    ``near_misses`` (hull clearance below ``near_miss_distance``, default half a hull length),
    ``min_separation`` [m] (the smallest hull clearance, 2 or more vessels) and ``episode_seconds`` — e.g. for SB3's
    ``VecMonitor(venv, info_keywords=("formation_rms_settled",))``. With ``hazards``: every step ``grounding``,
    ``ship_collision`` and ``hazard_clearance`` [m], and at every episode end the safety metrics of
    ``marine_formation.hazards.HAZARD_METRICS`` (clearances, closest approach, domain violations, COLREGs
    compliance, recovery).

    ## Version History

    * v5: the mean wind (``disturbances.BiasLoad``) is drawn once per env for its whole fleet, not per vessel
      (hulls 100 m apart met independent winds; the gusts stay each vessel's own); ``wind="per_vessel"`` restores
      it, and the v4 ids stay registered with it (``LEGACY_ENV_IDS``: their episodes as before to the last bits,
      the kernels having lost their fast-math flags, except over an ``eso_dsc_robust`` base on a model ship, now
      Froude-scaled); ``info`` adds ``formation_rms_lf_settled``.
    * v4: measurements carry their time tags (``info["measurement"]`` ``(n_vessels, 16)``: the sample time of each
      channel of eta and nu), and ``eso_dsc_robust`` compensates the latency from them; the default time steps
      are Froude-scaled on model ships (0.012 / 0.012 / 0.060 s on CyberShip II), so every model runs every
      scenario; the ``rough`` sea (and ``calm``, ``moderate``) is a wave field with first-order motion and the
      mean drift at the encounter angle (``disturbances.Sea``), the varying current kept in its range; scenarios
      ``mismatch-v2`` (the harmful direction), ``mismatch_heavy-v1``, ``rough_sea-v2``, ``hard-v2``; hull
      footprints are the L x B rectangles (exact clearances), no longer capsules.
    * v3: rewards ``decision_dt (1 - c / c_max)`` in ``[0, decision_dt]`` and no termination penalty (the same
      ordering of episodes as v2, scaled for standard algorithms); the effort term counts up to full thrust;
      stepping the Gymnasium env after its episode ended raises; every option held to a documented range, and
      options with no effect in the chosen mode refused (see Arguments).
    * v2: collisions, near misses and starts from the clearance between hull footprints (length and
      beam) instead of centre distances (``safety_distance`` is now a clearance, default contact;
      ``near_miss_distance`` default L/2 of clearance); eq. 35's period Froude-scaled on model ships;
      sensors with bias, update rate, latency and dropouts; the scenario suite.
    * v1: reward per simulated second, logarithmic and bounded, with a termination penalty;
      residual on the saturated base command; ``max_episode_steps`` the same through
      ``gym.make``; ``diverged`` means a diverged simulation (a vessel far from its slot
      is ``formation_lost``) and a diverging step is undone; one closed loop for every view.
    * v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "name": "marine_formation_v5", "is_parallelizable": True,
                "render_fps": 10}

    def __init__(self, config: FormationConfig | None = None, **kwargs):
        self.config = FormationConfig.build(config, **kwargs)
        self.task = make_task(self.config, n_envs=1)
        n = self.config.n_vessels
        self.possible_agents = [f"vessel_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._actions = np.zeros((1, n, 3))
        self._obs_space = spaces.Box(-OBS_CLIP, OBS_CLIP, (self.task.obs_dim,), np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        state_dim = self.task.state().shape[1]
        self.state_space = spaces.Box(-OBS_CLIP, OBS_CLIP, (state_dim,), np.float32)
        self.render_mode = self.config.render_mode
        self._np_random = None

    def observation_space(self, agent: str) -> spaces.Box:
        self._check_agent(agent)
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Box:
        self._check_agent(agent)
        return self._act_space

    def _check_agent(self, agent):
        if agent not in self._index:
            raise ValueError(f"unknown agent {agent!r}; agents are {self.possible_agents}")

    def reset(self, seed: int | None = None, options: dict | None = None):
        seed = _checks.seed(seed)
        if seed is not None or self._np_random is None:
            self._np_random, _ = seeding.np_random(seed)
        self.task.reset(None, [self._np_random], options)
        self.agents = list(self.possible_agents)
        self._reset_renderer()
        if self.render_mode == "human":
            self.render()
        return self._obs(), self._infos()

    def step(self, actions: dict):
        if not self.agents:
            raise RuntimeError("step() called before reset() or on a finished episode; call reset() first")
        task = self.task
        task.step_checked(self._action_array(actions))
        obs, infos = self._obs(), self._infos()
        rewards = dict(zip(self.possible_agents, task.rewards()[0].tolist()))
        term, trunc = bool(task.terminated[0]), bool(task.truncated[0])
        terminations = dict.fromkeys(self.agents, term)
        truncations = dict.fromkeys(self.agents, trunc)
        if term or trunc:
            self.agents = []
            metrics = task.episode_metrics(0)
            for d in infos.values():
                d.update(metrics)
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def _action_array(self, actions) -> np.ndarray:
        """``(1, n_vessels, 3)`` from ``{agent: action (3,)}``: real-number arrays of shape (3,) for every live
        agent and no other key (finiteness is checked by the task); anything else is refused by name."""
        a = self._actions
        # a plain dict only: a defaultdict would make a missing agent's action up on lookup
        if type(actions) is dict and len(actions) == len(self.possible_agents):
            try:  # the common case: an array of real numbers of shape (3,) per agent, copied without a check call
                for i, agent in enumerate(self.possible_agents):
                    x = actions[agent]
                    if type(x) is not np.ndarray or x.shape != (3,) or x.dtype.kind not in "fiu":
                        break
                    a[0, i] = x
                else:
                    return a
            except KeyError:
                pass
        if not isinstance(actions, Mapping):
            raise ValueError(f"actions must be a dict {{agent: action (3,)}} over {self.agents}, got "
                             f"{type(actions).__name__}")
        missing = [ag for ag in self.agents if ag not in actions]
        extra = [ag for ag in actions if ag not in self.agents]
        if missing or extra:
            raise ValueError(f"actions must have one entry per live agent; missing {missing}, unexpected {extra}")
        per_agent = [_checks.real_array(f"actions[{ag!r}]", actions[ag]) for ag in self.possible_agents]
        bad = {ag: act.shape for ag, act in zip(self.possible_agents, per_agent) if act.shape != (3,)}
        if bad:
            raise ValueError(f"each action must have shape (3,); got {bad}")
        a[0] = np.stack(per_agent)
        return a

    def _obs(self) -> dict:
        return dict(zip(self.possible_agents, self.task.observations()[0]))

    def _infos(self) -> dict:
        task = self.task
        meas = task.measurements()[0]  # a new array; tau_applied is its columns 7:10
        pos, head = task.errors()
        pos, head, clipped = pos[0].tolist(), head[0].tolist(), task.action_clipped[0].tolist()
        collision, diverged, lost = any(task.collided[0].tolist()), bool(task.diverged[0]), bool(task.lost[0])
        labelled, mixed = task.labelled, task.resolved.mixture is not None
        scenario = task.scenario_of(0)
        if labelled:
            expert, label = task.tau_base_used[0].copy(), task.expert_actions()[0]
        hazards = task.hazard_infos()
        if hazards:  # per env: the flags, then each vessel's clearance
            grounding, struck = bool(hazards["grounding"][0]), bool(hazards["ship_collision"][0])
            clearance = hazards["hazard_clearance"][0].tolist()
        out = {}
        for i, ag in enumerate(self.possible_agents):
            m = meas[i]
            d = out[ag] = {"tau_applied": m[7:10], "action_clipped": clipped[i], "measurement": m,
                           "position_error": pos[i], "heading_error": head[i], "collision": collision,
                           "diverged": diverged, "formation_lost": lost}
            if labelled:
                d["tau_expert"], d["expert_action"] = expert[i], label[i]
            if hazards:
                d["grounding"], d["ship_collision"], d["hazard_clearance"] = grounding, struck, clearance[i]
            if mixed:
                d["scenario"] = scenario
        return out

    def state(self) -> np.ndarray:
        return self.task.state()[0]
