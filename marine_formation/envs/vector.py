"""Native batched Gymnasium ``VectorEnv``s, every sub-env stepped in one batched call: a fleet per sub-env
(:class:`MarineFormationVectorEnv`, what ``gymnasium.make_vec`` returns) or a vessel per sub-env
(:class:`VesselVectorEnv`, parameter sharing for single-agent stacks)."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import _checks
from ..metrics import EPISODE_METRICS
from .config import MAX_ENVS, FormationConfig
from .rendering import RenderMixin
from .mixture import make_task
from .task import OBS_CLIP


class MarineFormationVectorEnv(RenderMixin, VectorEnv):
    """``num_envs`` copies of :class:`~marine_formation.envs.gym_env.MarineFormationEnv`.

    Same observations, actions, rewards and episode ends as the single env; the
    physics, controller and observations run batched. Autoreset follows
    Gymnasium 1.x ``NEXT_STEP`` semantics: the step after an episode ends
    resets that sub-env (its action is ignored) and returns its first
    observation with reward 0. Sub-env ``i`` seeded ``seed + i`` is identical to a
    single env seeded ``seed + i``. ``gymnasium.make_vec(ID, num_envs=N)``
    returns this class for the registered ids.
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}  # renders sub-env 0

    def __init__(self, num_envs: int = 1, config: FormationConfig | None = None, **kwargs):
        num_envs = _checks.integer("num_envs", num_envs, 1, MAX_ENVS)
        self.config = FormationConfig.build(config, **kwargs)
        self.num_envs = int(num_envs)
        self.task = make_task(self.config, n_envs=self.num_envs)
        V = self.config.n_vessels
        self.single_observation_space = spaces.Box(-OBS_CLIP, OBS_CLIP, (V * self.task.obs_dim,), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (V * 3,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = self.config.render_mode
        self._rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        if seed is not None:
            if np.ndim(seed) == 0:
                seeds = [_checks.seed(seed) + i for i in range(self.num_envs)]
            else:
                seeds = [_checks.seed(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or {self.num_envs} seeds, got {len(seeds)}")
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        self.task.reset(None, self._rngs, options)
        self._autoreset[:] = False
        return self._obs(), self._infos()

    def step(self, actions):
        a = _checks.real_array("actions", actions)
        if a.shape != self.action_space.shape:
            raise ValueError(f"actions must have shape {self.action_space.shape}, got {a.shape}")
        resetting = np.flatnonzero(self._autoreset)
        active = np.flatnonzero(~self._autoreset).astype(np.int64)
        self.task.step(a.reshape(self.num_envs, self.config.n_vessels, 3),
                       active=None if resetting.size == 0 else active)
        rewards = self.task.rewards().mean(axis=1)
        terminated = self.task.terminated.copy()
        truncated = self.task.truncated.copy()
        if resetting.size:
            self.task.reset(resetting, [self._rngs[i] for i in resetting])
            rewards[resetting] = 0.0
            terminated[resetting] = False
            truncated[resetting] = False
        self._autoreset = terminated | truncated
        infos = self._infos()
        ended = np.flatnonzero(self._autoreset)
        if ended.size:  # the episode metrics of the envs whose episode ended, Gymnasium's masked layout
            metrics = [self.task.episode_metrics(int(i)) for i in ended]
            for key in metrics[0]:
                values = np.zeros(self.num_envs, dtype=type(metrics[0][key]))
                mask = np.zeros(self.num_envs, dtype=bool)
                for i, m in zip(ended, metrics):
                    if key in m:
                        values[i], mask[i] = m[key], True
                infos[key], infos[f"_{key}"] = values, mask
        return self._obs(), rewards, terminated, truncated, infos

    def _obs(self) -> np.ndarray:
        return self.task.observations().reshape(self.num_envs, -1)

    def _infos(self) -> dict:
        info = self.task.infos()
        mask = np.ones(self.num_envs, dtype=bool)
        out = dict(info)
        out.update({f"_{k}": mask for k in info})
        return out

    def close_extras(self, **kwargs):
        RenderMixin.close(self)


class VesselVectorEnv(VectorEnv):
    """Every vessel of every fleet one sub-env: ``num_envs = n_fleets * n_vessels`` sub-envs of one vessel's
    observation ``(obs_dim,)``, action ``(3,)`` and own reward: parameter sharing through a plain Gymnasium
    ``VectorEnv``, for single-agent stacks (RLlib's ``SingleAgentEnvRunner``, CleanRL-style loops).

    Sub-env ``k`` is vessel ``k % n_vessels`` of fleet ``k // n_vessels``, as in
    :class:`~marine_formation.envs.sb3.SharedPolicyVecEnv`; the fleets are a
    :class:`MarineFormationVectorEnv` (one compiled call steps them all; fleet ``f`` seeded ``seed + f``). A
    fleet's episode ends for all its vessels at once; autoreset is Gymnasium's ``NEXT_STEP`` (the step after
    the end resets the fleet, ignores its actions and returns its first observations with reward 0). Infos:
    the episode metrics at an episode's end, masked, per vessel (the fleet's).
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, config: FormationConfig | None = None, **kwargs):
        config = FormationConfig.build(config, **kwargs)
        V = config.n_vessels
        num_envs = _checks.integer("num_envs", num_envs, V, MAX_ENVS * V)
        if num_envs % V:
            raise ValueError(f"num_envs ({num_envs}) must be a multiple of n_vessels ({V}): every sub-env is one "
                             "vessel of a whole fleet")
        self.fleets = MarineFormationVectorEnv(num_envs // V, config)
        self.config, self.n_vessels, self.num_envs = config, V, int(num_envs)
        self.single_observation_space = spaces.Box(-OBS_CLIP, OBS_CLIP, (self.fleets.task.obs_dim,), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        self.fleets.reset(seed=seed, options=options)
        return self._obs(), {}

    def step(self, actions):
        a = _checks.real_array("actions", actions)
        if a.shape != self.action_space.shape:
            raise ValueError(f"actions must have shape {self.action_space.shape}, got {a.shape}")
        resetting = self.fleets._autoreset.copy()
        _, _, terminated, truncated, infos = self.fleets.step(a.reshape(self.fleets.num_envs, -1))
        rewards = self.fleets.task.rewards()
        rewards[resetting] = 0.0
        V = self.n_vessels
        out = {k: np.repeat(v, V, axis=0) for k, v in infos.items()
               if k.lstrip("_") in EPISODE_METRICS}  # per vessel, only at episode ends (masked)
        return (self._obs(), rewards.reshape(-1), np.repeat(terminated, V), np.repeat(truncated, V), out)

    def _obs(self) -> np.ndarray:
        return self.fleets.task.observations().reshape(self.num_envs, -1)
