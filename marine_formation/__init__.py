"""marine_formation: leader-follower formation of Fossen 3-DOF vessels for RL and control.

    import marine_formation, gymnasium
    env = marine_formation.parallel_env(n_vessels=3)      # PettingZoo ParallelEnv
    env = gymnasium.make("MarineFormation-v4")            # centralised Gymnasium env
    venv = gymnasium.make_vec("MarineFormation-v4", num_envs=64)  # native batched VectorEnv
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from .control import DSCWithoutESO, ESODSC, NonlinearPD
from .envs import FormationConfig, MarineFormationEnv, MarineFormationParallelEnv, MarineFormationVectorEnv
from .params import VESSEL_MODELS, VesselModel, cybership2, fss_supply_vessel, get_vessel_model, northern_clipper
from .scenarios import SUITE, get_scenario, scenario_names
from .sim import Simulator
from .defaults import DECISION_DT, ENV_ID, ENV_VERSION, EPISODE_STEPS, RESIDUAL_ENV_ID, TRACKING_ENV_ID
from .trajectories import Mission

__version__ = "1.0.0"

MAX_EPISODE_STEPS = EPISODE_STEPS  # of every registered id

ENV_IDS = {
    ENV_ID: {},
    RESIDUAL_ENV_ID: {"action_mode": "residual"},
    TRACKING_ENV_ID: {"n_vessels": 1},
}
#: The previous version, still registered so that results measured on it (the shipped policy families were trained
#: and scored on v4) can be rerun: v5 with each vessel's own mean wind (``wind="per_vessel"``). Its episodes match
#: v4's to the last bits (numba's fast-math flags are gone), except over an ``eso_dsc_robust`` base on a model ship,
#: whose gains are now Froude-scaled.
LEGACY_ENV_IDS = {name.replace(f"-v{ENV_VERSION}", "-v4"): {**kwargs, "wind": "per_vessel"}
                  for name, kwargs in ENV_IDS.items()}

for _id, _kwargs in {**ENV_IDS, **LEGACY_ENV_IDS}.items():
    if _id not in registry:
        register(
            id=_id,
            entry_point="marine_formation.envs.gym_env:MarineFormationEnv",
            vector_entry_point="marine_formation.envs.vector:MarineFormationVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=dict(_kwargs),
        )


def parallel_env(**config) -> MarineFormationParallelEnv:
    """The PettingZoo parallel env; ``config`` as in :class:`FormationConfig`."""
    return MarineFormationParallelEnv(**config)


def env(**config):
    """The PettingZoo AEC form of :func:`parallel_env` (via ``parallel_to_aec``)."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(**config))


__all__ = [
    "parallel_env", "env", "ENV_IDS", "LEGACY_ENV_IDS", "FormationConfig", "MarineFormationEnv", "MarineFormationParallelEnv",
    "MarineFormationVectorEnv", "ESODSC", "DSCWithoutESO", "NonlinearPD", "VesselModel", "VESSEL_MODELS",
    "northern_clipper", "fss_supply_vessel", "cybership2", "get_vessel_model", "Simulator", "Mission",
    "scenario_names", "get_scenario", "SUITE", "DECISION_DT", "EPISODE_STEPS",
]
