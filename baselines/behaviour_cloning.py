"""Behaviour cloning of the in-loop expert with history in the input, scored on held-out seeds.

    marine-formation dataset --scenario nominal --controller eso_dsc_robust --episodes 100 --npz runs/nominal.npz
    python baselines/behaviour_cloning.py --npz runs/nominal.npz --history 8 --out runs/bc_nominal
    marine-formation benchmark --scenarios nominal --controllers eso_dsc_robust,torch:runs/bc_nominal/policy.pt

The expert is stateful (its observer integrates a disturbance estimate), so the clone sees the last
``--history`` observations of its vessel (a frame stack, oldest first: ``imitation.stack_history``). One
network is shared by every vessel; it fits the expert's labels by mean squared error. Written to ``--out``:
``policy.pt`` (the network's state dict) and ``policy.json`` (env options, history, obs_dim, hidden size,
the data and training config), which ``marine-formation benchmark`` reads as ``torch:PATH``; and ``score.json`` when scored.
"""

from __future__ import annotations

import argparse
import sys
import json
import time
from pathlib import Path

import numpy as np

from marine_formation.defaults import DECISION_DT, EPISODE_SECONDS


def load_episodes(npz: str | None = None, dataset_id: str | None = None, episodes: int | None = None):
    """Episodes (dicts of ``observations (T + 1, D)``, ``actions (T, A)``) and metadata, from an npz of
    ``marine-formation dataset`` or a Minari dataset id."""
    if npz:
        from marine_formation.datasets import read_npz

        eps, meta = read_npz(npz)
    else:
        from marine_formation.extras import require

        minari = require("minari", "datasets", "reading a Minari dataset")
        dataset = minari.load_dataset(dataset_id)
        eps = [{"observations": e.observations, "actions": e.actions,
                "infos": {"expert_action": e.infos["expert_action"]}} for e in dataset.iterate_episodes()]
        env = dataset.recover_environment()
        stored = dataset.storage.metadata
        meta = {"env_options": dict(env.spec.kwargs), "ref_min_score": stored.get("ref_min_score"),
                "ref_max_score": stored.get("ref_max_score"), "n_vessels": env.unwrapped.config.n_vessels}
        env.close()
    return eps[:episodes] if episodes else eps, meta


def training_arrays(eps: list[dict], n_vessels: int, history: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-vessel inputs ``(samples, history * obs_dim)`` and the expert's labels ``(samples, 3)`` (the
    ``expert_action`` infos: the actions themselves in a dataset collected without action noise)."""
    from marine_formation.imitation import stack_history

    xs, ys = [], []
    for ep in eps:
        T = len(ep["actions"])
        obs = np.asarray(ep["observations"][:T], dtype=np.float32).reshape(T, n_vessels, -1)
        xs.append(stack_history(obs, history).reshape(T * n_vessels, -1))
        labels = ep["infos"]["expert_action"][:T] if "infos" in ep else ep["actions"]  # == actions unless noisy
        ys.append(np.asarray(labels, dtype=np.float32).reshape(T * n_vessels, 3))
    return np.concatenate(xs), np.concatenate(ys)


def fit(x: np.ndarray, y: np.ndarray, hidden: int = 256, epochs: int = 10, lr: float = 1e-3, batch: int = 1024,
        seed: int = 0, network=None):
    """An MLP ``(history * obs_dim) -> hidden -> hidden -> 3`` (tanh output) fitted by MSE; ``network`` to
    continue training one. Returns ``(network, final epoch's mean loss)``."""
    from marine_formation.extras import require

    torch = require("torch", "rl", "behaviour cloning")
    torch.manual_seed(seed)
    if network is None:
        from marine_formation.imitation import mlp

        network = mlp(x.shape[1], hidden, y.shape[1])
    opt = torch.optim.Adam(network.parameters(), lr=lr)
    X, Y = torch.from_numpy(x), torch.from_numpy(y)
    generator = torch.Generator().manual_seed(seed)
    loss_mean = float("nan")
    for _ in range(epochs):
        order = torch.randperm(len(X), generator=generator)
        total = 0.0
        for i in range(0, len(X), batch):
            idx = order[i:i + batch]
            loss = torch.mean((network(X[idx]) - Y[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        loss_mean = total / len(X)
    network.eval()
    return network, loss_mean


def policy_env_options(dataset_options: dict) -> dict:
    """The clone acts in force mode at the dataset's decision step (no shadow expert needed to score it)."""
    return {"action_mode": "force", "decision_dt": dataset_options["decision_dt"],
            "scenario": dataset_options["scenario"]}


def save(network, out: Path, history: int, obs_dim: int, env: dict, config: dict) -> Path:
    import torch

    out.mkdir(parents=True, exist_ok=True)
    path = out / "policy.pt"
    torch.save(network.state_dict(), str(path))
    hidden = network[0].out_features
    path.with_suffix(".json").write_text(json.dumps({"env": env, "history": history, "obs_dim": obs_dim,
                                                     "hidden": hidden, "config": config}, indent=1))
    return path


def score(path: Path, scenario: str, controller: str, meta: dict, seeds: int = 10, seconds: float = EPISODE_SECONDS,
          decision_dt: float = DECISION_DT) -> dict:
    """The clone and its expert on ``seeds`` held-out seeds through the benchmark: late RMS of both and the
    clone's normalised score ``(R - ref_min) / (ref_max - ref_min)`` with the dataset's reference scores."""
    from marine_formation.benchmark import BenchmarkConfig, run

    config = BenchmarkConfig((scenario,), (controller, f"torch:{path}"), seeds=seeds, seconds=seconds,
                             decision_dt=decision_dt)
    records = run(config, quiet=True)["records"]
    name = next(r["controller"] for r in records if r["controller"] != controller)

    def of(c, key):
        return np.array([r[key] for r in records if r["controller"] == c])

    ret = of(name, "return")
    normalised = (ret - meta["ref_min_score"]) / (meta["ref_max_score"] - meta["ref_min_score"])
    return {"scenario": scenario, "seeds": seeds, "normalised_score": float(normalised.mean()),
            "normalised_score_per_seed": normalised.tolist(), "return": float(ret.mean()),
            "expert_return": float(of(controller, "return").mean()),
            "formation_rms_settled": float(of(name, "formation_rms_settled").mean()),
            "expert_formation_rms_settled": float(of(controller, "formation_rms_settled").mean()),
            "terminated": int(of(name, "terminated").sum())}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--npz", default=None, help="an npz written by marine-formation dataset")
    p.add_argument("--dataset-id", default=None, help="or a Minari dataset id")
    p.add_argument("--episodes", type=int, default=None, help="use the first N episodes (default all)")
    p.add_argument("--history", type=int, default=8, help="observations per input, oldest first")
    p.add_argument("--hidden", type=int, default=256)
    p.add_argument("--epochs", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--score-seeds", type=int, default=10, help="held-out seeds to score on (0: do not score)")
    p.add_argument("--out", default="runs/bc")
    args = p.parse_args(argv)
    args.command = " ".join(["python", f"baselines/{Path(__file__).name}", *(sys.argv[1:] if argv is None else argv)])
    if (args.npz is None) == (args.dataset_id is None):
        p.error("give exactly one of --npz and --dataset-id")
    if args.history < 1:
        p.error(f"--history must be at least 1, got {args.history}")
    start = time.perf_counter()
    eps, meta = load_episodes(args.npz, args.dataset_id, args.episodes)
    n_vessels = int(meta["n_vessels"])
    x, y = training_arrays(eps, n_vessels, args.history)
    network, loss = fit(x, y, args.hidden, args.epochs, seed=args.seed)
    obs_dim = x.shape[1] // args.history
    config = {**vars(args), "samples": len(x), "loss": loss, "dataset_episodes": len(eps)}
    path = save(network, Path(args.out), args.history, obs_dim, policy_env_options(meta["env_options"]), config)
    print(f"{len(eps)} episodes, {len(x):,} vessel samples; training MSE {loss:.4g} "
          f"(the labels' variance {float(y.var(axis=0).mean()):.4g}); wrote {path} in {time.perf_counter() - start:.0f} s")
    result = {"path": str(path), "loss": loss}
    if args.score_seeds:
        opts = meta["env_options"]
        result["score"] = score(path, opts["scenario"], opts["base_controller"], meta, args.score_seeds,
                                opts["max_episode_steps"] * opts["decision_dt"], opts["decision_dt"])
        (Path(args.out) / "score.json").write_text(json.dumps(result["score"], indent=1))
        s = result["score"]
        print(f"held-out {s['scenario']}: normalised score {s['normalised_score']:.3f}, late RMS "
              f"{s['formation_rms_settled']:.4g} m against the expert's {s['expert_formation_rms_settled']:.4g} m, "
              f"{s['terminated']} terminated")
    return result


if __name__ == "__main__":
    main()
