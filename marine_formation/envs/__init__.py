"""Environment views of the formation task: PettingZoo, Gymnasium, vector and SB3."""

from .config import FormationConfig, RewardWeights
from .gym_env import MarineFormationEnv
from .parallel import MarineFormationParallelEnv
from .task import FormationTask
from .vector import MarineFormationVectorEnv
from .wrappers import MeasurementObservation

__all__ = ["FormationConfig", "RewardWeights", "FormationTask", "MarineFormationEnv", "MarineFormationParallelEnv",
           "MarineFormationVectorEnv", "MeasurementObservation"]
