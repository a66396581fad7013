"""Policies as the benchmark, the datasets and any script use them: controller specs (``eso_dsc_robust``,
``sb3:PATH.zip``, ``torch:PATH.pt``, ``export:DIR``, ``module:callable``; :mod:`.specs`), the files policies are
kept in (:mod:`.formats`), SB3 models loaded without unpickling (:mod:`.sb3`) and residuals that shape the base's
command (:mod:`.shaping`). Everything here has SB3's ``predict(observation, deterministic=True) -> (action,
state)``."""

from .formats import ExportedPolicies, ObservationNormalizer, export_policies, read_json
from .sb3 import SB3_ALGOS, TRUST_FLAG, PerVessel, load_sb3
from .shaping import LowPass, MovingAverage
from .specs import BUILTIN, FILE_KINDS, MPC, ControllerSpec, ZeroAction, expand, mpc_available, resolve

__all__ = ["BUILTIN", "FILE_KINDS", "MPC", "SB3_ALGOS", "TRUST_FLAG", "ControllerSpec", "ExportedPolicies",
           "LowPass", "MovingAverage", "ObservationNormalizer", "PerVessel", "ZeroAction", "expand",
           "export_policies", "load_sb3", "mpc_available", "read_json", "resolve"]
