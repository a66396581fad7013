"""The formation env in other multi-agent libraries: RLlib, TorchRL and SuperSuit.

Each function imports its library only when called (an ImportError names the extra). They are
thin: the libraries' own wrappers do the work, so what a user of that library already knows
applies unchanged; these functions only fix the choices that matter for this env.

| library | function | what it returns |
|---|---|---|
| RLlib | :func:`rllib_env` (the env creator), :func:`register_rllib` | ``ParallelPettingZooEnv`` of the parallel env (multi-agent: shared or per-vessel policies) |
| RLlib | :func:`rllib_vessel_env`, ``register_rllib(formulation="vessels")`` | a ``VesselVectorEnv``: every vessel a sub-env of RLlib's single-agent runner (one shared policy, vectorised) |
| RLlib | :func:`rllib_fleet_env`, ``register_rllib(formulation="fleets")`` | a ``MarineFormationVectorEnv``: every fleet a sub-env, with :class:`~marine_formation.rllib_modules.FleetModule` sharing one policy over the vessel axis (the fastest) |
| TorchRL | :func:`torchrl_batched_env` | a batched ``EnvBase``: the fleets its batch, the vessels one group (VMAS-style; train with this) |
| TorchRL | :func:`torchrl_env` | ``PettingZooWrapper`` of one parallel env, the vessels in one group |
| SuperSuit | :func:`supersuit_vec_env` | an SB3 ``VecEnv``: every vessel one env |

When to use which for one shared policy with SB3: :class:`~marine_formation.envs.sb3.SharedPolicyVecEnv`
steps all fleets in one compiled call and runs the residual base batched over them (5x faster with 8
fleets, 13x with 256 in residual mode on the project's 2-core machine: ``marine-formation bench`` prints
both); the SuperSuit path steps one PettingZoo env per fleet through
``pettingzoo_env_to_vec_env_v1`` and ``concat_vec_envs_v1`` and is the one to use for wrappers
written against PettingZoo (frame stacks, observation padding for heterogeneous agents) or to
compare with other PettingZoo envs trained the same way.
"""

from __future__ import annotations

import gymnasium as gym
from pettingzoo.utils.wrappers import BaseParallelWrapper

from . import parallel_env
from .extras import require
from .metrics import EPISODE_METRICS

RLLIB_ENV_NAME = "marine_formation"
RLLIB_VESSELS_ENV_NAME = "marine_formation_vessels"
RLLIB_FLEETS_ENV_NAME = "marine_formation_fleets"


def rllib_env(env_config: dict | None = None):
    """RLlib's env creator: ``ParallelPettingZooEnv(parallel_env(**env_config))``.

    ``env_config`` holds :class:`~marine_formation.envs.FormationConfig` options (RLlib passes them
    as an ``EnvContext``, a dict whose ``worker_index`` and ``vector_index`` are attributes).
    """
    wrappers = require("ray.rllib.env.wrappers.pettingzoo_env", "rllib", "the RLlib env")
    return wrappers.ParallelPettingZooEnv(parallel_env(**dict(env_config or {})))


def rllib_vessel_env(env_config: dict | None = None):
    """RLlib's vector env creator for the per-vessel formulation: a
    :class:`~marine_formation.envs.vector.VesselVectorEnv` of ``env_config["num_envs"]`` vessel sub-envs (RLlib
    adds ``num_envs`` in its ``"vector_entry_point"`` vectorisation mode; default one fleet), the rest
    :class:`~marine_formation.envs.FormationConfig` options.

    RLlib's multi-agent runner steps its sub-envs one by one in Python, each a ``ParallelPettingZooEnv``; here
    the single-agent runner sees every vessel of every fleet as one env of one vector env that the native core
    steps in one call, so one shared policy samples at the core's speed (``experiments/scripts/rllib_sampling.py``)."""
    from .envs import FormationConfig
    from .envs.vector import VesselVectorEnv

    config = dict(env_config or {})
    n = config.pop("num_envs", None)
    return VesselVectorEnv(FormationConfig.build(**config).n_vessels if n is None else n, **config)


class EpisodeInfos(gym.vector.VectorWrapper):
    """A vector env whose infos hold only the episode metrics (``marine_formation.metrics.EPISODE_METRICS``), at
    the step an episode ends, in Gymnasium's masked layout, as :class:`~marine_formation.envs.vector.VesselVectorEnv`
    gives them: the per-step diagnostics are left out.

    RLlib's single-agent runner splits a vector env's infos into one dict per sub-env and step, keeps them in its
    episodes and pickles them to the learner's process; with the 8 per-step diagnostics that doubled the time of an
    iteration of 6,400 fleet-steps (``experiments/scripts/rllib_iteration.py``, experiments/learning-log.md), none of it read by PPO."""

    def reset(self, *, seed=None, options=None):
        obs, _ = self.env.reset(seed=seed, options=options)
        return obs, {}

    def step(self, actions):
        obs, rewards, terminated, truncated, infos = self.env.step(actions)
        return obs, rewards, terminated, truncated, {k: v for k, v in infos.items() if k.lstrip("_") in EPISODE_METRICS}


def rllib_fleet_env(env_config: dict | None = None):
    """RLlib's vector env creator for the fleet formulation: a
    :class:`~marine_formation.envs.MarineFormationVectorEnv` of ``env_config["num_envs"]`` fleets (one sub-env a
    fleet, its vessels' observations and actions concatenated, the fleet's mean reward), the rest
    :class:`~marine_formation.envs.FormationConfig` options. Train it with
    :class:`~marine_formation.rllib_modules.FleetModule`, which applies one policy to every vessel:
    RLlib's per-sub-env bookkeeping is then paid once per fleet step instead of once per vessel step."""
    from .envs import MarineFormationVectorEnv

    config = dict(env_config or {})
    return EpisodeInfos(MarineFormationVectorEnv(config.pop("num_envs", 1), **config))


def register_rllib(name: str | None = None, formulation: str = "multi-agent") -> str:
    """Register an env creator with Ray Tune under ``name`` (for ``PPOConfig().environment(name)``):
    :func:`rllib_env` (``formulation="multi-agent"``, default name ``"marine_formation"``) or
    :func:`rllib_vessel_env` (``"vessels"``, default name ``"marine_formation_vessels"``; run it with
    ``.env_runners(gym_env_vectorize_mode="vector_entry_point", num_envs_per_env_runner=fleets * n_vessels)``) or
    :func:`rllib_fleet_env` (``"fleets"``, default ``"marine_formation_fleets"``, ``num_envs_per_env_runner=fleets``,
    with ``FleetModule``)."""
    creators = {"multi-agent": (RLLIB_ENV_NAME, rllib_env), "vessels": (RLLIB_VESSELS_ENV_NAME, rllib_vessel_env),
                "fleets": (RLLIB_FLEETS_ENV_NAME, rllib_fleet_env)}
    if formulation not in creators:
        raise ValueError(f"formulation must be one of {sorted(creators)}, got {formulation!r}")
    registry = require("ray.tune.registry", "rllib", "the RLlib env")
    default, creator = creators[formulation]
    registry.register_env(name or default, creator)
    return name or default


class PerStepInfos(BaseParallelWrapper):
    """The parallel env with the same info keys at every step: the episode metrics that the last step adds
    are left out (TorchRL builds its info spec from the reset's infos and rejects a key that appears
    later). The per-step diagnostics (errors, applied thrust, the measurement) stay."""

    def reset(self, seed=None, options=None):
        obs, infos = self.env.reset(seed=seed, options=options)
        self.info_keys = {agent: tuple(info) for agent, info in infos.items()}
        return obs, infos

    def step(self, actions):
        obs, rewards, terminations, truncations, infos = self.env.step(actions)
        infos = {agent: {k: info[k] for k in self.info_keys[agent]} for agent, info in infos.items()}
        return obs, rewards, terminations, truncations, infos


def torchrl_env(device: str = "cpu", seed: int | None = None, return_state: bool = False, **config):
    """TorchRL's ``PettingZooWrapper`` of the parallel env, the vessels grouped as ``"vessels"``.

    The group's tensordict holds ``("vessels", "observation")`` of shape ``(n_vessels, obs_dim)``,
    ``("vessels", "action")``, ``("vessels", "reward")``, the per-vessel ``done`` flags and the per-step
    infos (:class:`PerStepInfos`), so one network applied along the vessel dimension is a shared policy
    (IPPO); ``return_state=True`` adds ``"state"``, the env's global state, for a centralised critic
    (MAPPO). ``seed`` seeds the env's generator, as TorchRL's ``set_seed``: the wrapper resets once when it is
    built, so the first ``reset()`` is the parallel env's second episode after ``reset(seed=seed)``. ``config``
    as in :class:`~marine_formation.envs.FormationConfig`.
    """
    pettingzoo = require("torchrl.envs.libs.pettingzoo", "torchrl", "the TorchRL env")
    env = parallel_env(**config)
    return pettingzoo.PettingZooWrapper(PerStepInfos(env), group_map={"vessels": list(env.possible_agents)},
                                        return_state=return_state, use_mask=False, categorical_actions=False,
                                        seed=seed, device=device)


def torchrl_batched_env(n_fleets: int = 1, device: str = "cpu", seed: int | None = None, return_state: bool = True,
                        **config):
    """TorchRL's view of ``n_fleets`` fleets stepped together: a ``torchrl.envs.EnvBase`` of ``batch_size
    [n_fleets]`` over the native vector core, the vessels in the group ``"vessels"``, the global ``"state"`` for
    a centralised critic and the episode metrics as ``("episode", metric)`` entries
    (:class:`~marine_formation.envs.batched_torchrl.FormationTorchRLEnv`). Fleet ``f`` seeded ``seed + f`` plays
    the parallel env seeded ``seed + f``. ``config`` as in :class:`~marine_formation.envs.FormationConfig`."""
    require("torchrl", "torchrl", "the batched TorchRL env")
    from .envs.batched_torchrl import FormationTorchRLEnv

    return FormationTorchRLEnv(n_fleets, device=device, seed=seed, return_state=return_state, **config)


def supersuit_vec_env(n_fleets: int = 1, **config):
    """SB3 ``VecEnv`` of ``n_fleets`` parallel envs through SuperSuit, every vessel one SB3 env.

    ``pettingzoo_env_to_vec_env_v1`` then ``concat_vec_envs_v1(..., base_class="stable_baselines3")``
    (SuperSuit's documented path). Env ``k`` is vessel ``k % n_vessels`` of fleet ``k // n_vessels``, as in
    :class:`~marine_formation.envs.sb3.SharedPolicyVecEnv`. One repair: SuperSuit 3.11's SB3 wrapper forwards
    ``seed()`` to a vec env that has none (an ``AttributeError`` on SB3 >= 2, which seeds through
    ``VecEnv.seed`` before ``reset``); here ``seed(s)`` is kept for the next ``reset()``, which seeds fleet
    ``f`` with ``s + f`` (SuperSuit's own ``reset(seed=s)``).
    """
    ss = require("supersuit", "supersuit", "the SuperSuit vec env")
    wrapper = require("supersuit.vector.sb3_vector_wrapper", "supersuit", "the SuperSuit vec env")
    if int(n_fleets) != n_fleets or n_fleets < 1:
        raise ValueError(f"n_fleets must be a positive integer, got {n_fleets!r}")

    class SeededSB3VecEnv(wrapper.SB3VecEnvWrapper):
        _next_seed = None

        def seed(self, seed=None):
            self._next_seed = seed
            return [None if seed is None else seed + k // config_n for k in range(self.num_envs)]

        def reset(self, seed=None, options=None):
            seed, self._next_seed = (self._next_seed if seed is None else seed), None
            observations, self.reset_infos = self.venv.reset(seed=seed, options=options)
            return observations

    env = parallel_env(**config)
    config_n = env.config.n_vessels
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    concat = ss.concat_vec_envs_v1(vec, int(n_fleets), num_cpus=0, base_class="stable_baselines3")
    return SeededSB3VecEnv(concat.venv)
