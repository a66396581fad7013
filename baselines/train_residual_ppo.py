"""Residual RL: PPO learns a bounded correction on top of the ESO+DSC expert.

    python baselines/train_residual_ppo.py --timesteps 200000

``tau = sat(tau_expert + kappa * tau_max * a)``; the policy's mean output layer
starts at zero so training starts from the expert's behaviour (Silver et al.
2018). One shared policy for every vessel (``SharedPolicyVecEnv``).
"""

from __future__ import annotations

import argparse



def zero_init_action_head(model) -> None:
    """Make the initial policy mean exactly zero: the residual starts as the expert."""
    import torch

    with torch.no_grad():
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()


def run(timesteps: int = 200_000, n_fleets: int = 8, seed: int = 0, save: str | None = None,
        env_kwargs: dict | None = None, verbose: int = 1):
    from stable_baselines3 import PPO

    from marine_formation.envs.sb3 import SharedPolicyVecEnv

    venv = SharedPolicyVecEnv(n_fleets=n_fleets, action_mode="residual", **(env_kwargs or {}))
    venv.seed(seed)
    model = PPO("MlpPolicy", venv, n_steps=max(16, min(256, timesteps // venv.num_envs)), batch_size=64,
                learning_rate=3e-4, seed=seed, verbose=verbose, device="cpu",
                policy_kwargs=dict(log_std_init=-2.0))
    zero_init_action_head(model)
    model.learn(timesteps)
    if save:
        model.save(save)
    return model


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--timesteps", type=int, default=200_000)
    p.add_argument("--fleets", type=int, default=8)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--save", default="residual_ppo")
    a = p.parse_args()
    run(a.timesteps, a.fleets, a.seed, a.save)
