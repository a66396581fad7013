"""Stable-Baselines3 ``VecEnv`` with parameter sharing: every vessel of every fleet is one SB3 env.

This is how most multi-agent users train one shared policy with SB3 (PPO, SAC, ...):

    from stable_baselines3 import PPO
    from marine_formation.envs.sb3 import SharedPolicyVecEnv

    venv = SharedPolicyVecEnv(n_fleets=8, n_vessels=3, action_mode="residual")
    PPO("MlpPolicy", venv).learn(100_000)

SB3 env ``k`` is vessel ``k % n_vessels`` of fleet ``k // n_vessels``. Each
vessel receives its own observation and reward (see the parallel env's tables);
a fleet's episode ends for all its vessels at once and the fleet is reset in the
same step (SB3 semantics), the last observation kept in
``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]`` set on
truncation, and the episode's physical metrics (see the parallel env's Info). Per-step diagnostics
(errors, applied thrust, the measurement) are in
``venv.task.infos()``, not in SB3's info dicts. The residual expert runs batched
over all fleets.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

from .. import _checks
from .config import MAX_ENVS, FormationConfig
from .mixture import make_task
from .task import OBS_CLIP

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError as exc:  # pragma: no cover - depends on the install
    raise ImportError(
        "SharedPolicyVecEnv needs stable-baselines3: pip install 'marine-formation[rl]'"
    ) from exc


class SharedPolicyVecEnv(VecEnv):
    """``n_fleets`` formation envs flattened into ``n_fleets * n_vessels`` SB3 envs."""

    def __init__(self, n_fleets: int = 1, config: FormationConfig | None = None, **kwargs):
        n_fleets = _checks.integer("n_fleets", n_fleets, 1, MAX_ENVS)
        self.config = FormationConfig.build(config, **kwargs)
        self.n_fleets, self.n_vessels = int(n_fleets), self.config.n_vessels
        self.task = make_task(self.config, n_envs=self.n_fleets)
        obs_space = spaces.Box(-OBS_CLIP, OBS_CLIP, (self.task.obs_dim,), np.float32)
        act_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.render_mode = None
        super().__init__(self.n_fleets * self.n_vessels, obs_space, act_space)
        self._rngs = [seeding.np_random(None)[0] for _ in range(self.n_fleets)]
        self._actions = np.zeros((self.n_fleets, self.n_vessels, 3))

    def seed(self, seed: int | None = None):
        """SB3's ``seed``: env ``k`` gets ``seed + k``; ``seed`` None or an int >= 0 (booleans refused)."""
        return super().seed(_checks.seed(seed))

    def _take_seeds(self) -> None:
        seeds = self._seeds[:: self.n_vessels]
        for f, s in enumerate(seeds):
            if s is not None:
                self._rngs[f] = seeding.np_random(_checks.seed(s))[0]
        self._reset_seeds()

    def reset(self):
        self._take_seeds()
        options = self._options[0] or None
        self.task.reset(None, self._rngs, options)
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return self.task.observations().reshape(self.num_envs, -1)

    def scenarios(self) -> np.ndarray:
        """``(num_envs,)`` the suite scenario each SB3 env (vessel) plays this episode: a mixture's draw per fleet
        (the per-step twin of the ``info["scenario"]`` an episode's end reports), ``None`` outside the suite."""
        return np.repeat(np.asarray(self.task.scenarios(), dtype=object), self.n_vessels)

    def step_async(self, actions: np.ndarray) -> None:
        a = _checks.real_array("actions", actions)
        if a.shape != (self.num_envs, 3):
            raise ValueError(f"actions must have shape ({self.num_envs}, 3), got {a.shape}")
        self._actions[:] = a.reshape(self.n_fleets, self.n_vessels, 3)

    def step_wait(self):
        task = self.task
        task.step(self._actions)
        obs = task.observations()
        rewards = task.rewards().reshape(-1).astype(np.float32)
        done_fleets = task.terminated | task.truncated
        dones = np.repeat(done_fleets, self.n_vessels)
        # per-step diagnostics stay in ``self.task.infos()``: thousands of dicts a step would cost
        # more than the physics; SB3 only needs the episode-end entries
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for f in np.flatnonzero(done_fleets):
            for v in range(self.n_vessels):
                infos[f * self.n_vessels + v] = {"terminal_observation": obs[f, v].copy(),
                                                 "TimeLimit.truncated": bool(task.truncated[f]),
                                                 **task.episode_metrics(int(f))}
        if task.resolved.mixture is not None:
            for f in np.flatnonzero(done_fleets):
                for v in range(self.n_vessels):
                    infos[f * self.n_vessels + v]["scenario"] = task.scenario_of(int(f))
        finished = np.flatnonzero(done_fleets)
        if finished.size:
            task.reset(finished, [self._rngs[f] for f in finished])
            obs = task.observations()
        return obs.reshape(self.num_envs, -1), rewards, dones, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return [getattr(self, method_name)(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


class ConcatVecEnv(VecEnv):
    """SB3 VecEnvs with equal spaces side by side as one: one policy trains on fleets of several sizes at once
    (``SharedPolicyVecEnv`` of 3-vessel fleets beside one of ``fleet10``'s, each vessel an SB3 env either way).

    Env ``k`` of the whole is env ``k - start`` of the part whose range holds it; ``seed(s)`` seeds part ``p`` with
    ``s + start_p``, so every env gets the seed it would get from SB3's own ``seed`` on the whole."""

    def __init__(self, parts: list[VecEnv]):
        if not parts:
            raise ValueError("ConcatVecEnv needs at least one VecEnv, got none")
        first = parts[0]
        for part in parts[1:]:
            if part.observation_space != first.observation_space or part.action_space != first.action_space:
                raise ValueError(f"ConcatVecEnv's parts must share their spaces: {first.observation_space}, "
                                 f"{first.action_space} against {part.observation_space}, {part.action_space}")
        self.parts = list(parts)
        self.starts = np.cumsum([0] + [p.num_envs for p in self.parts])
        self.rows = [slice(int(a), int(b)) for a, b in zip(self.starts[:-1], self.starts[1:])]  # each part's envs
        self.render_mode = None
        super().__init__(int(self.starts[-1]), first.observation_space, first.action_space)

    def seed(self, seed: int | None = None):
        seeds = super().seed(seed)
        for part, start in zip(self.parts, self.starts):
            part.seed(seeds[int(start)])
        return seeds

    def reset(self):
        self._reset_seeds()
        observations = [part.reset() for part in self.parts]
        self.reset_infos = [info for part in self.parts for info in part.reset_infos]
        return np.concatenate(observations)

    def scenarios(self) -> np.ndarray:
        """``(num_envs,)`` each env's scenario this episode, from its part's ``scenarios()``."""
        return np.concatenate([np.asarray(part.scenarios(), dtype=object) for part in self.parts])

    def step_async(self, actions: np.ndarray) -> None:
        a = _checks.real_array("actions", actions)
        if a.shape[0] != self.num_envs:
            raise ValueError(f"actions must have {self.num_envs} rows, got shape {a.shape}")
        for part, rows in zip(self.parts, self.rows):
            part.step_async(a[rows])

    def step_wait(self):
        results = [part.step_wait() for part in self.parts]
        return (np.concatenate([r[0] for r in results]), np.concatenate([r[1] for r in results]),
                np.concatenate([r[2] for r in results]), [info for r in results for info in r[3]])

    def close(self) -> None:
        for part in self.parts:
            part.close()

    def _each(self, indices):
        """(part, its local index) for each global index."""
        for k in self._get_indices(indices):
            p = int(np.searchsorted(self.starts, k, side="right")) - 1
            yield self.parts[p], k - int(self.starts[p])

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [part.get_attr(attr_name, [k])[0] for part, k in self._each(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for part, k in self._each(indices):
            part.set_attr(attr_name, value, [k])

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return [part.env_method(method_name, *method_args, indices=[k], **method_kwargs)[0]
                for part, k in self._each(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [part.env_is_wrapped(wrapper_class, [k])[0] for part, k in self._each(indices)]
