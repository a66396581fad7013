"""Starting a PPO residual somewhere other than zero: its policy's mean fitted, before PPO, to the residual that
replaces the base's sway and yaw command by the mean of its last K commands
(:class:`marine_formation.policies.MovingAverage`), from the vessel observations that hold those commands
(``observe_base_history``). ``train.py --start-average K`` (and ``--start-average-on``, ``--start-average-balance``)
call :func:`start_at_average`; ``--critic-warmup`` trains the critic alone first (:func:`actor_parameters`)."""

from __future__ import annotations

from typing import Sequence

import numpy as np


def actor_parameters(model) -> list:
    """The parameters of a PPO policy's action distribution (its network, mean layer and log std), not its critic's."""
    policy = model.policy
    return [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters(), policy.log_std]


def average_targets(observations: np.ndarray, window: int, options: dict) -> np.ndarray:
    """The residual actions that replace the base's sway and yaw command by the mean of its last ``window``
    commands (what :class:`marine_formation.policies.MovingAverage` plays), from vessel observations that hold the
    base's command and at least ``window - 1`` past ones (``observe_base_history``): ``(n, obs_dim) -> (n, 3)``."""
    from marine_formation.envs.config import FormationConfig
    from marine_formation.envs.outputs import thrust_column
    from marine_formation.policies.shaping import shaped_residual

    c = FormationConfig.build(**options).resolved
    first = thrust_column(c.n_neighbours) + 3  # the base's current command, then its past ones, newest first
    commands = observations[:, first:first + 3 * window].reshape(len(observations), window, 3)
    return shaped_residual(commands.mean(axis=1), commands[:, 0], c.residual_gain)


def start_at_average(model, venv, window: int, options: dict, steps: int, epochs: int = 100, batch: int = 512,
                     on: Sequence[str] | None = None, balance: float = 0.0) -> dict:
    """Fit the PPO policy's mean to :func:`average_targets` on ``steps`` decision steps of the base alone (zero
    residual) before PPO starts; the value network and log std stay as they are. ``on``: the scenarios whose
    steps get the average as their target, the others zero (the base's own command), so the policy has to tell
    them apart from what it observes; ``None``: every step. Adam over ``epochs`` passes of minibatches of
    ``batch``, its rate annealed from 1e-3 to 1e-5 (400 full-batch steps, the first version, fitted the gate of
    ``on`` too coarsely: experiments/learning-log.md, "The gated generalist").
    ``balance``: each scenario's steps weighted by ``(P_on / P_s) ** balance``, ``P_s`` the power of the average's
    correction on scenario ``s`` and ``P_on`` on the ``on`` scenarios, so a share of it applied where it is small
    (slow thrusters alone: the scenario most hurt by the average's delay) costs more than its size says.
    Returns the fit's RMS error and, per scenario, the share of the average the fitted mean applies (the
    least-squares slope of its sway/yaw actions on the average's: 1 = the average, 0 = the base)."""
    import torch

    observations, names = [venv.reset()], [venv.unwrapped.scenarios()]
    zero = np.zeros((venv.num_envs, 3), dtype=np.float32)
    for _ in range(steps - 1):
        observations.append(venv.step(zero)[0])
        names.append(venv.unwrapped.scenarios())
    obs, names = np.concatenate(observations).astype(np.float32), np.concatenate(names).astype(str)
    average = average_targets(obs, window, options)
    rows_of = {name: names == name for name in sorted(set(names))}
    chosen = np.ones(len(obs), dtype=bool) if on is None else np.isin(names, list(on))
    target = torch.as_tensor(np.where(chosen[:, None], average, 0.0).astype(np.float32))
    x = torch.as_tensor(obs)
    weight = np.ones(len(obs), dtype=np.float32)
    if balance and on is not None and chosen.any():
        target_power = float(np.mean(average[chosen, 1:] ** 2))
        for rows in rows_of.values():
            weight[rows] = (target_power / (float(np.mean(average[rows, 1:] ** 2)) + 1e-12)) ** balance
        weight /= weight.mean()
    weight = torch.as_tensor(weight)[:, None]
    policy = model.policy

    def mean_of(rows):
        return policy.action_net(policy.mlp_extractor.forward_actor(policy.extract_features(rows)))

    optimiser = torch.optim.Adam(actor_parameters(model), lr=1e-3)  # the log std gets no gradient from the mean
    batch = min(batch, len(x))
    per_epoch = len(x) // batch
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, epochs * per_epoch, eta_min=1e-5)
    shuffle = torch.Generator().manual_seed(int(model.seed or 0))
    for _ in range(epochs):
        order = torch.randperm(len(x), generator=shuffle)
        for k in range(per_epoch):
            rows = order[k * batch:(k + 1) * batch]
            optimiser.zero_grad()
            (weight[rows] * (mean_of(x[rows]) - target[rows]) ** 2).mean().backward()
            optimiser.step()
            schedule.step()
    with torch.no_grad():
        mean = mean_of(x)
        loss = float(torch.nn.functional.mse_loss(mean, target))
    fitted = mean.numpy()[:, 1:]
    share = {name: float(np.sum(fitted[rows] * average[rows, 1:]) / max(np.sum(average[rows, 1:] ** 2), 1e-12))
             for name, rows in rows_of.items()}
    return {"rms_error": loss ** 0.5, "share_of_average": share}


