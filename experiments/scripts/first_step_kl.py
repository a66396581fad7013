"""How far PPO's minibatch steps move the from-scratch MAPPO policy, and what its KL stop sees of it.

    .venv-torchrl/bin/python experiments/scripts/first_step_kl.py [--seed 0]

One batch of ``baselines/torchrl_ppo.py``'s from-scratch recipe (force mode, 8 fleets x 512 decisions of 2 s, the
``nominal`` scenario) is collected with the fresh policy, then trained on as the recipe does (Adam 3e-4,
minibatches of 85 fleet-steps, the clipped objective with the L2 value loss), without a KL stop.

1. *The start*: the KL of the policy to the collecting one after each of the first 8 steps, on 2,000 of the
   batch's samples, under TorchRL's default initialisation of the action head's mean rows and under the
   script's (orthogonal, gain 0.01, as SB3), both with the log std at -2 on every observation.
2. *The stop's view* (the script's start): over 3 epochs of 48 minibatches, per epoch the KL on 2,000 samples
   and, on each minibatch before its step, the two estimates a stop could use: TorchRL's ``kl_approx`` (the mean
   of ``-log r``) and SB3's (``(r - 1) - log r``, ``torchrl_ppo.approx_kl``), with how many cross the recipe's
   stop, 1.5 x 0.02 = 0.03.
"""

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "baselines"))

FORCE = {"scenario": "nominal", "action_mode": "force", "decision_dt": 2.0, "max_episode_steps": 300}
MINIBATCH, STOP = 85, 1.5 * 0.02


def fresh(start: str, seed: int):
    """The recipe's policy and loss, one collected batch (flat) and an optimiser."""
    import torch
    import torchrl_ppo
    from torchrl.collectors import Collector

    from marine_formation.integrations import torchrl_batched_env

    torch.manual_seed(seed)
    args = torchrl_ppo.parse_args(["--fleets", "8", "--frames", "4096", "--gamma", "0.99", "--critic-loss", "l2"])
    env = torchrl_batched_env(8, seed=seed, **FORCE)
    policy, _, loss = torchrl_ppo.build(env, args)
    params = policy.module[0].module[0].params
    last = max(params.keys(), key=int)
    library = params[last, "weight"][:3].clone(), params[last, "bias"][:3].clone()
    torchrl_ppo.init_last_layer(policy, -2.0, zero_mean=False)
    if start == "torchrl":
        with torch.no_grad():
            params[last, "weight"][:3], params[last, "bias"][:3] = library
    batch = next(iter(Collector(env, policy, frames_per_batch=4096, total_frames=4096)))
    with torch.no_grad():
        loss.value_estimator(batch, params=loss.critic_network_params, target_params=loss.target_critic_network_params)
    return policy, loss, batch.reshape(-1), torch.optim.Adam(loss.parameters(), 3e-4)


def step(loss, optimiser, minibatch):
    import torch

    parts = loss(minibatch)
    optimiser.zero_grad()
    (parts["loss_objective"] + parts["loss_critic"] + parts["loss_entropy"]).backward()
    torch.nn.utils.clip_grad_norm_(loss.parameters(), 1.0)
    optimiser.step()
    return parts["kl_approx"].item()  # TorchRL's estimate, from the forward before this step


def main() -> None:
    import torch
    import torchrl_ppo

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    generator = torch.Generator().manual_seed(args.seed)
    print("1. the start: KL on 2,000 samples after each of the first 8 steps")
    for start, label in (("torchrl", "TorchRL's default mean rows"), ("small", "orthogonal mean rows, gain 0.01")):
        policy, loss, flat, optimiser = fresh(start, args.seed)
        order = torch.randperm(flat.shape[0], generator=generator)
        probe, kls = flat[order[:2000]], []
        for k in range(8):
            step(loss, optimiser, flat[order[k * MINIBATCH:(k + 1) * MINIBATCH]])
            kls.append(torchrl_ppo.approx_kl(policy, probe))
        print(f"{label:>34}: first batch's mean |pre-tanh mean| {flat['vessels', 'loc'].abs().mean().item():.4f}; "
              + " ".join(f"{k:.4f}" for k in kls), flush=True)
    print(f"2. the stop's view (gain 0.01 start): per epoch of {flat.shape[0] // MINIBATCH} minibatches")
    policy, loss, flat, optimiser = fresh("small", args.seed)
    for epoch in range(3):
        order = torch.randperm(flat.shape[0], generator=generator)
        mean_log, sb3 = [], []
        for k in range(flat.shape[0] // MINIBATCH):
            minibatch = flat[order[k * MINIBATCH:(k + 1) * MINIBATCH]]
            sb3.append(torchrl_ppo.approx_kl(policy, minibatch))
            mean_log.append(step(loss, optimiser, minibatch))
        print(f"epoch {epoch + 1}: KL on 2,000 samples {torchrl_ppo.approx_kl(policy, flat[order[:2000]]):.4f}; "
              f"minibatch estimates, largest / over {STOP:.2f}: TorchRL's kl_approx {max(mean_log):.4f} / "
              f"{sum(k > STOP for k in mean_log)}, SB3's {max(sb3):.4f} / {sum(k > STOP for k in sb3)}", flush=True)


if __name__ == "__main__":
    main()
