"""The defaults several layers share, defined once: the env's config, the datasets, the benchmark, the
reproduction runner and the training scripts import them from here."""

PHYSICS_DT = 0.1  # s: RK4 step of the plant
CONTROL_DT = 0.1  # s: the controller's period (the paper's)
DECISION_DT = 0.5  # s: the agent's decision step
EPISODE_STEPS = 1200  # decision steps of an episode: 600 s at DECISION_DT
EPISODE_SECONDS = EPISODE_STEPS * DECISION_DT  # s: the benchmark's, the datasets' and the training scripts' episode
MAX_EPISODE_STEPS = 10**9  # memory does not grow with the episode (ReferenceTable); 16 years at 0.5 s

__all__ = ["PHYSICS_DT", "CONTROL_DT", "DECISION_DT", "EPISODE_STEPS", "EPISODE_SECONDS", "MAX_EPISODE_STEPS", "ENV_VERSION", "ENV_ID",
           "RESIDUAL_ENV_ID", "TRACKING_ENV_ID"]

#: The env ids' version (``MarineFormation-v5``, ...): every id below and the registry's are built from it.
ENV_VERSION = 5
#: The force-mode env: what the benchmark scores every controller in (its results record it) and datasets record.
ENV_ID = f"MarineFormation-v{ENV_VERSION}"
RESIDUAL_ENV_ID = f"MarineFormationResidual-v{ENV_VERSION}"
TRACKING_ENV_ID = f"MarineVesselTracking-v{ENV_VERSION}"
