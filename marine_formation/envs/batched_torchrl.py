"""A batched TorchRL env over the native vector core: one ``EnvBase`` whose batch is the fleets (the ``torchrl``
extra; build it with :func:`marine_formation.integrations.torchrl_batched_env`).

VMAS-style: every fleet of the batch steps in the one compiled call of
:class:`~marine_formation.envs.task.FormationTask` (the core the Gymnasium vector env and ``SharedPolicyVecEnv``
step), and the vessels are one group, so a TorchRL multi-agent module applied along the vessel dimension is a
shared policy and BenchMARL-style code runs unchanged:

| key | shape | what |
|---|---|---|
| ``("vessels", "observation")`` | ``[fleets, n_vessels, obs_dim]`` | each vessel's observation (the parallel env's) |
| ``("vessels", "action")`` | ``[fleets, n_vessels, 3]`` | in ``[-1, 1]`` (force or residual, by ``action_mode``) |
| ``("vessels", "reward")`` | ``[fleets, n_vessels, 1]`` | each vessel's reward |
| ``("vessels", "done" / "terminated" / "truncated")`` | ``[fleets, n_vessels, 1]`` | the fleet's flags, per vessel |
| ``"done"``, ``"terminated"``, ``"truncated"`` | ``[fleets, 1]`` | a fleet's episode ends for all its vessels at once |
| ``"state"`` | ``[fleets, 9 n_vessels + 1]`` | the true global state for a centralised critic (``return_state``) |
| ``("episode", metric)`` | ``[fleets]`` | the episode metrics (:data:`marine_formation.metrics.EPISODE_METRICS`) at the step an episode ends, 0 elsewhere |

Resets follow TorchRL's convention: the env never resets itself; ``step_and_maybe_reset`` (collectors,
``rollout``) passes ``"_reset"`` masks and only those fleets start new episodes. Fleet ``f`` seeded ``seed + f``
plays the parallel env seeded ``seed + f`` step for step (``tests/compat/test_torchrl.py``).
"""

from __future__ import annotations

import numpy as np
import torch
from gymnasium.utils import seeding
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from .. import _checks
from ..hazards.world import HAZARD_METRICS
from ..metrics import EPISODE_METRICS
from .config import MAX_ENVS, FormationConfig
from .mixture import make_task
from .task import OBS_CLIP

GROUP = "vessels"
FLAGS = ("done", "terminated", "truncated")


class FormationTorchRLEnv(EnvBase):
    """``n_fleets`` formation envs as one TorchRL env of ``batch_size=[n_fleets]``; ``config`` as in
    :class:`~marine_formation.envs.FormationConfig`."""

    def __init__(self, n_fleets: int = 1, config: FormationConfig | None = None, *, device="cpu",
                 seed: int | None = None, return_state: bool = True, **kwargs):
        n_fleets = _checks.integer("n_fleets", n_fleets, 1, MAX_ENVS)
        self.config = FormationConfig.build(config, **kwargs)
        super().__init__(device=device, batch_size=torch.Size([n_fleets]))
        self.n_fleets, self.n_vessels = int(n_fleets), self.config.n_vessels
        self.task = make_task(self.config, n_envs=self.n_fleets)
        self.return_state = bool(return_state)
        self._rngs = [seeding.np_random(None)[0] for _ in range(self.n_fleets)]
        self._make_specs()
        if seed is not None:
            self.set_seed(seed)

    # ----------------------------------------------------------------------------------------------- specs
    @property
    def _metric_keys(self) -> tuple:
        """The episode metrics of the ``episode`` entry: the formation's, and the hazards' where the env has any."""
        hazards = any(not t.hazards.empty for t in getattr(self.task, "members", [self.task]))
        return tuple(EPISODE_METRICS) + (tuple(HAZARD_METRICS) if hazards else ())

    def _make_specs(self) -> None:
        F, V, D = self.n_fleets, self.n_vessels, self.task.obs_dim
        flags = lambda shape: {k: Categorical(2, shape=(*shape, 1), dtype=torch.bool, device=self.device)
                               for k in FLAGS}
        observation = {GROUP: Composite(observation=Bounded(-OBS_CLIP, OBS_CLIP, (F, V, D), dtype=torch.float32,
                                                            device=self.device), shape=(F, V)),
                       "episode": Composite({k: Unbounded((F,), dtype=torch.float32, device=self.device)
                                             for k in self._metric_keys}, shape=(F,))}
        if self.return_state:
            state_dim = self.task.state().shape[1]
            observation["state"] = Bounded(-OBS_CLIP, OBS_CLIP, (F, state_dim), dtype=torch.float32,
                                           device=self.device)
        self.observation_spec = Composite(observation, shape=(F,))
        self.action_spec = Composite({GROUP: Composite(action=Bounded(-1.0, 1.0, (F, V, 3), dtype=torch.float32,
                                                                      device=self.device), shape=(F, V))},
                                     shape=(F,))
        self.reward_spec = Composite({GROUP: Composite(reward=Unbounded((F, V, 1), dtype=torch.float32,
                                                                        device=self.device), shape=(F, V))},
                                     shape=(F,))
        self.done_spec = Composite({**flags((F,)), GROUP: Composite(flags((F, V)), shape=(F, V))}, shape=(F,))

    # ------------------------------------------------------------------------------------------ seed, reset
    def _set_seed(self, seed: int | None) -> None:
        seed = _checks.seed(seed) if seed is not None else None
        self._rngs = [seeding.np_random(None if seed is None else seed + f)[0] for f in range(self.n_fleets)]

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None
        if tensordict is not None:
            if "_reset" in tensordict.keys():
                mask = tensordict.get("_reset").reshape(self.n_fleets)
            elif (GROUP, "_reset") in tensordict.keys(True):
                mask = tensordict.get((GROUP, "_reset")).reshape(self.n_fleets, -1).any(-1)
        if mask is None or bool(mask.all()):
            self.task.reset(None, self._rngs)
        else:
            envs = np.flatnonzero(mask.cpu().numpy())
            if envs.size:
                self.task.reset(envs, [self._rngs[i] for i in envs])
        F = self.n_fleets
        out = self._outputs(np.zeros(F, dtype=bool), np.zeros(F, dtype=bool))
        out.exclude((GROUP, "reward"), inplace=True)
        return out

    # ------------------------------------------------------------------------------------------------- step
    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        actions = tensordict.get((GROUP, "action")).detach().to("cpu", torch.float64).numpy()
        self.task.step_checked(actions.reshape(self.n_fleets, self.n_vessels, 3))
        return self._outputs(self.task.terminated.copy(), self.task.truncated.copy())

    def _outputs(self, terminated: np.ndarray, truncated: np.ndarray) -> TensorDict:
        F, V = self.n_fleets, self.n_vessels
        as_tensor = lambda x, dtype=torch.float32: torch.as_tensor(x, dtype=dtype, device=self.device)
        term = as_tensor(terminated, torch.bool).reshape(F, 1)
        trunc = as_tensor(truncated, torch.bool).reshape(F, 1)
        done = term | trunc
        group = {"observation": as_tensor(self.task.observations()),
                 "reward": as_tensor(self.task.rewards()).reshape(F, V, 1),
                 "done": done.unsqueeze(1).expand(F, V, 1).clone(),
                 "terminated": term.unsqueeze(1).expand(F, V, 1).clone(),
                 "truncated": trunc.unsqueeze(1).expand(F, V, 1).clone()}
        keys = self._metric_keys
        metrics = np.zeros((len(keys), F), dtype=np.float32)
        for f in np.flatnonzero(done.cpu().numpy().ravel()):
            values = self.task.episode_metrics(int(f))
            metrics[:, f] = [values.get(k, np.nan) for k in keys]  # NaN: a hazard metric with nothing to measure
        out = {GROUP: TensorDict(group, batch_size=(F, V), device=self.device),
               "episode": TensorDict(dict(zip(keys, as_tensor(metrics))), batch_size=(F,),
                                     device=self.device),
               "done": done, "terminated": term, "truncated": trunc}
        if self.return_state:
            out["state"] = as_tensor(self.task.state())
        return TensorDict(out, batch_size=(F,), device=self.device)
