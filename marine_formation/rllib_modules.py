"""RLlib modules for the fleet formulation (the ``rllib`` extra; imported by RLlib's workers by this path).

In the fleet formulation RLlib's single-agent runner steps a :class:`~marine_formation.envs.MarineFormationVectorEnv`
of fleets (one sub-env a fleet: observation ``(n_vessels * obs_dim,)``, action ``(n_vessels * 3,)``, the fleet's
mean reward), so RLlib's per-sub-env bookkeeping is paid once per fleet, not once per vessel.
:class:`FleetModule` keeps the policy a per-vessel one: each vessel's action distribution comes from its own
observation alone, through one MLP shared by every vessel (``share_policy=True``, parameter sharing over the vessel
axis, the same network the other formulations train) or through one MLP per vessel (``share_policy=False``: RLlib's
"per-vessel policies" at the fleet formulation's speed); a diagonal Gaussian over the fleet's ``n_vessels * 3``
actions. The value is a centralised critic on the whole fleet's observation (MAPPO's) in both cases.
"""

from __future__ import annotations

import torch
from ray.rllib.core.columns import Columns
from ray.rllib.core.rl_module.apis import ValueFunctionAPI
from ray.rllib.core.rl_module.torch import TorchRLModule

ACT_DIM = 3  # per vessel: surge, sway, yaw


def mlp(sizes: list[int]) -> torch.nn.Sequential:
    layers = []
    for k, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers.append(torch.nn.Linear(a, b))
        if k < len(sizes) - 2:
            layers.append(torch.nn.Tanh())
    return torch.nn.Sequential(*layers)


class FleetModule(TorchRLModule, ValueFunctionAPI):
    """``model_config``: ``n_vessels`` (required), ``fcnet_hiddens`` (default ``[64, 64]``), ``share_policy``
    (default ``True``)."""

    def setup(self):
        self.n_vessels = int(self.model_config["n_vessels"])
        self.share_policy = bool(self.model_config.get("share_policy", True))
        hidden = list(self.model_config.get("fcnet_hiddens", [64, 64]))
        total = self.observation_space.shape[0]
        if total % self.n_vessels or self.action_space.shape[0] != ACT_DIM * self.n_vessels:
            raise ValueError(f"a fleet observation of {total} and action of {self.action_space.shape[0]} do not "
                             f"split into {self.n_vessels} vessels of {ACT_DIM} actions")
        self.obs_dim = total // self.n_vessels
        # each vessel: its 3 action means, then their 3 log stds (the layout baselines/rllib_ppo.py starts at base)
        sizes = [self.obs_dim, *hidden, 2 * ACT_DIM]
        self.pi = mlp(sizes) if self.share_policy else torch.nn.ModuleList(mlp(sizes) for _ in range(self.n_vessels))
        if not self.inference_only:
            self.vf = mlp([total, *hidden, 1])

    def vessel_network(self, k: int) -> torch.nn.Module:
        """Vessel ``k``'s policy network: its observation in, its 3 means and 3 log stds out."""
        return self.pi if self.share_policy else self.pi[k]

    def vessel_outputs(self, obs: torch.Tensor) -> torch.Tensor:
        """``(..., n_vessels, 6)``: each vessel's network on its own observation."""
        per_vessel = obs.reshape(*obs.shape[:-1], self.n_vessels, self.obs_dim)
        if self.share_policy:
            return self.pi(per_vessel)
        return torch.stack([net(per_vessel[..., k, :]) for k, net in enumerate(self.pi)], dim=-2)

    def _forward(self, batch, **kwargs):
        out = self.vessel_outputs(batch[Columns.OBS])
        means, log_stds = out[..., :ACT_DIM], out[..., ACT_DIM:]
        flat = lambda x: x.reshape(*x.shape[:-2], self.n_vessels * ACT_DIM)
        return {Columns.ACTION_DIST_INPUTS: torch.cat([flat(means), flat(log_stds)], dim=-1)}

    def compute_values(self, batch, embeddings=None):
        return self.vf(batch[Columns.OBS]).squeeze(-1)
