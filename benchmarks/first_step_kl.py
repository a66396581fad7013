"""How far one PPO minibatch step moves the from-scratch MAPPO policy, under two starts of its action head.

    .venv-torchrl/bin/python benchmarks/first_step_kl.py [--steps 8] [--seed 0]

One batch of ``baselines/torchrl_ppo.py``'s from-scratch recipe (force mode, 8 fleets x 512 decisions of 2 s,
the ``nominal`` scenario) is collected with the fresh policy; then ``--steps`` Adam steps (3e-4, minibatches of
85 fleet-steps, the clipped objective with the L2 value loss) are taken, and after each the approximate KL of the
policy to the collecting one (TorchRL's ``kl_approx``, per vessel) is printed on 2,000 of the batch's samples.
Two starts: TorchRL's default initialisation of the mean's rows, and the script's (orthogonal, gain 0.01, as SB3),
both with the log std at -2 on every observation. The recipe's KL stop is at 1.5 x 0.02 = 0.03.
"""

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "baselines"))

FORCE = {"scenario": "nominal", "action_mode": "force", "decision_dt": 2.0, "max_episode_steps": 300}


def kl_after_steps(start: str, steps: int, seed: int) -> tuple[list[float], float]:
    """The KL after each step, and the first batch's mean |pre-tanh mean action|."""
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
    flat = batch.reshape(-1)
    order = torch.randperm(flat.shape[0], generator=torch.Generator().manual_seed(seed))
    probe = flat[order[:2000]]
    optimiser, kls = torch.optim.Adam(loss.parameters(), 3e-4), []
    for k in range(steps):
        parts = loss(flat[order[k * 85:(k + 1) * 85]])
        optimiser.zero_grad()
        (parts["loss_objective"] + parts["loss_critic"] + parts["loss_entropy"]).backward()
        torch.nn.utils.clip_grad_norm_(loss.parameters(), 1.0)
        optimiser.step()
        with torch.no_grad():
            kls.append(loss(probe)["kl_approx"].item())
    return kls, flat["vessels", "loc"].abs().mean().item()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=8)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    for start, label in (("torchrl", "TorchRL's default mean rows"), ("small", "orthogonal mean rows, gain 0.01")):
        kls, loc = kl_after_steps(start, args.steps, args.seed)
        print(f"{label:>34}: first batch's mean |pre-tanh mean| {loc:.4f}; KL after each step "
              + " ".join(f"{k:.4f}" for k in kls), flush=True)


if __name__ == "__main__":
    main()
