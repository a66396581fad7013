"""DAgger with the stateful in-loop expert: the clone drives, the expert labels its trajectory, data aggregate.

    marine-formation dataset --scenario nominal --controller eso_dsc_robust --episodes 100 --npz runs/nominal.npz
    python baselines/dagger.py --npz runs/nominal.npz --episodes 20 --iterations 6 --out runs/dagger_nominal
    marine-formation benchmark --scenarios nominal --controllers eso_dsc_robust,torch:runs/dagger_nominal/policy.pt

Iteration 0 is behaviour cloning on the dataset's first ``--episodes`` episodes. Each further iteration rolls
out ``--rollouts`` episodes on new training seeds with DAgger's mixture (each vessel plays the expert's label
with probability ``beta = --beta0 ** i``, the clone's action otherwise: ``marine_formation.imitation.collect``),
where the expert runs in shadow and its observer follows the measurements and thrust of the clone's own
trajectory; the labelled steps join the data and the clone trains ``--epochs`` more epochs on all of it.
The policy is saved like ``behaviour_cloning.py``'s (``torch:PATH`` for the benchmark), with ``dagger.csv``
(beta, data size, loss and wall time per iteration) and, with ``--score-seeds`` > 0, ``score.json`` (the final
policy on held-out seeds).
"""

from __future__ import annotations

import argparse
import sys
import csv
import json
import time
from pathlib import Path

import numpy as np

try:
    from .behaviour_cloning import fit, load_episodes, policy_env_options, save, score, training_arrays
except ImportError:  # run as a script: python baselines/dagger.py
    from behaviour_cloning import fit, load_episodes, policy_env_options, save, score, training_arrays

TRAINING_SEED = 1000  # DAgger's rollouts: never a dataset seed (0 + k) nor a held-out one (10 000 + k)


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--npz", default=None)
    p.add_argument("--dataset-id", default=None)
    p.add_argument("--episodes", type=int, default=20, help="expert episodes of iteration 0")
    p.add_argument("--iterations", type=int, default=6)
    p.add_argument("--rollouts", type=int, default=8, help="episodes collected per iteration")
    p.add_argument("--beta0", type=float, default=0.5, help="beta_i = beta0 ** i")
    p.add_argument("--history", type=int, default=8)
    p.add_argument("--hidden", type=int, default=256)
    p.add_argument("--epochs", type=int, default=10, help="epochs of iteration 0")
    p.add_argument("--more-epochs", type=int, default=4, help="epochs of each later iteration")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--score-seeds", type=int, default=10)
    p.add_argument("--out", default="runs/dagger")
    args = p.parse_args(argv)
    args.command = " ".join(["python", f"baselines/{Path(__file__).name}", *(sys.argv[1:] if argv is None else argv)])
    if (args.npz is None) == (args.dataset_id is None):
        p.error("give exactly one of --npz and --dataset-id")
    if args.iterations < 0 or args.rollouts < 1 or not 0.0 <= args.beta0 <= 1.0:
        p.error("--iterations >= 0, --rollouts >= 1 and --beta0 in [0, 1]")
    import marine_formation as mf
    from marine_formation.imitation import HistoryPolicy, collect

    start = time.perf_counter()
    eps, meta = load_episodes(args.npz, args.dataset_id, args.episodes)
    opts, V = meta["env_options"], int(meta["n_vessels"])
    x, y = training_arrays(eps, V, args.history)
    network, loss = fit(x, y, args.hidden, args.epochs, seed=args.seed)
    obs_dim = x.shape[1] // args.history
    env = mf.parallel_env(**opts)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [{"iteration": 0, "beta": 1.0, "samples": len(x), "loss": loss, "wall_s": time.perf_counter() - start}]
    print(f"iteration 0 (behaviour cloning): {len(x):,} samples, loss {loss:.4g}")
    for i in range(1, args.iterations + 1):
        beta = args.beta0 ** i
        learner = HistoryPolicy(network, V, obs_dim, args.history)
        data = collect(env, learner, args.rollouts, beta, seed=TRAINING_SEED + (i - 1) * args.rollouts)
        new = [{"observations": np.concatenate([data["observations"][data["episode"] == k].reshape(-1, V * obs_dim),
                                                data["final_observations"][k].reshape(1, -1)]),
                "actions": data["expert_actions"][data["episode"] == k].reshape(-1, V * 3)}
               for k in range(args.rollouts)]
        nx, ny = training_arrays(new, V, args.history)
        x, y = np.concatenate([x, nx]), np.concatenate([y, ny])
        network, loss = fit(x, y, args.hidden, args.more_epochs, seed=args.seed + i, network=network)
        late = float(np.mean(np.abs(data["observations"][:, :, :2]).max(axis=(1, 2))[-100:]))
        rows.append({"iteration": i, "beta": beta, "samples": len(x), "loss": loss,
                     "wall_s": time.perf_counter() - start})
        print(f"iteration {i}: beta {beta:.3f}, {len(x):,} samples, loss {loss:.4g}, rollouts' last 100 steps' "
              f"largest scaled slot error {late:.3g}")
    config = {**vars(args), "samples": len(x), "wall_s": time.perf_counter() - start}
    path = save(network, out, args.history, obs_dim, policy_env_options(opts), config)
    with open(out / "dagger.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    result = {"path": str(path), "rows": rows}
    if args.score_seeds:
        result["score"] = s = score(path, opts["scenario"], opts["base_controller"], meta, args.score_seeds,
                                    opts["max_episode_steps"] * opts["decision_dt"], opts["decision_dt"])
        (out / "score.json").write_text(json.dumps(s, indent=1))
        print(f"held-out {s['scenario']}: normalised score {s['normalised_score']:.3f}, late RMS "
              f"{s['formation_rms_settled']:.4g} m against the expert's {s['expert_formation_rms_settled']:.4g} m, "
              f"{s['terminated']} terminated; {config['wall_s']:.0f} s in all")
    return result


if __name__ == "__main__":
    main()
