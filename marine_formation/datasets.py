"""Imitation-learning datasets from the in-loop expert: batched collection, Minari's format and an npz.

    marine-formation dataset --scenario nominal --controller eso_dsc_robust --episodes 100 \\
        --dataset-id marine_formation/nominal-eso_dsc_robust-v0 --npz nominal.npz

**Layout: one fleet per episode, vessels stacked.** An episode is one fleet in the centralised Gymnasium env
(``MarineFormation-v5``): observation ``(n_vessels * obs_dim,)``, action ``(n_vessels * 3,)``, the fleet's mean
reward and its episode end, so ``dataset.recover_environment()`` rebuilds exactly the env and scenario that
produced it, and a shared per-vessel policy reads its samples as ``reshape(T, n_vessels, -1)``. One dataset
per vessel would repeat the fleet's reward and episode ends per vessel and lose which vessels flew together.

**The expert.** The env runs in force mode with ``expert_labels=True``: the controller runs in shadow inside
the closed loop, and the agent plays its label ``info["expert_action"]`` every decision step. Played at the
default 0.5 s decision step, this agent holds the formation as the controller does at its own 0.1 s rate
(late RMS of ``eso_dsc_robust``: 0.128 against 0.123 m on ``nominal``, 0.267 against 0.254 m on ``rtk``, by
``experiments/scripts/held_labels.py``), and it is exactly what a cloned policy imitates.

**Per step** the infos carry ``measurement`` ``(n_vessels, 16)`` (what the expert read, with its time tags) and
``expert_action`` ``(n_vessels, 3)``, and the episode metrics (``marine_formation.metrics.EPISODE_METRICS``)
as one value per step, NaN except at the episode's last step. **Reference scores** for
``minari.get_normalized_score``: ``ref_min_score`` is the mean return of the zero action and ``ref_max_score``
that of the expert, each over ``reference_episodes`` (default 100) episodes on the held-out seeds from
10 000 (the benchmark's), never the dataset's own seeds (from ``seed``, default 0). Beside them the late
formation RMS of both (``ref_formation_rms_settled``, ``zero_action_formation_rms_settled``): the benchmark's
normalised score is the expert's late RMS over a policy's, which stays sensitive near the expert where the
return is not (a clone with 1.8x the expert's error keeps 0.92 of its normalised return, 0.56 of this score).
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Callable

import numpy as np

from .defaults import DECISION_DT, ENV_ID, EPISODE_SECONDS
from .metrics import EPISODE_METRICS

REFERENCE_SEED = 10_000
AUTHOR = "marine_formation developers"


def code_permalink() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        release = version("marine-formation")
    except PackageNotFoundError:  # run from a source tree
        release = "source"
    return f"marine_formation/datasets.py, marine-formation {release} (the collecting code: `collect`)"


def env_options(scenario: str, controller: str, decision_dt: float = DECISION_DT, seconds: float = EPISODE_SECONDS) -> dict:
    """The options of the env a dataset is collected in and recovered as."""
    from ._checks import positive

    steps = positive("seconds", seconds) / positive("decision_dt", decision_dt)
    return {"scenario": scenario, "action_mode": "force", "expert_labels": True, "base_controller": controller,
            "decision_dt": float(decision_dt), "max_episode_steps": int(round(steps))}


def expert_policy(obs: np.ndarray, info: dict) -> np.ndarray:
    """The expert as an agent: it plays its own label."""
    return info["expert_action"].reshape(len(obs), -1)


def zero_policy(obs: np.ndarray, info: dict) -> np.ndarray:
    return np.zeros((len(obs), info["expert_action"].shape[1] * 3), dtype=np.float32)


def rollouts(options: dict, episodes: int, seed: int = 0, policy: Callable = expert_policy,
             n_envs: int = 64) -> list[dict]:
    """``episodes`` episodes (episode ``k`` seeded ``seed + k``) of the centralised env played by
    ``policy(obs (n, D), info) -> actions (n, A)``, batched ``n_envs`` at a time on the vector env.

    Each episode is a dict of ``observations (T + 1, D)`` (the first and the last included), ``actions (T, A)``,
    ``rewards``, ``terminations``, ``truncations`` ``(T,)``, ``infos`` (arrays of ``T + 1`` entries) and ``seed``.
    """
    from .envs.vector import MarineFormationVectorEnv

    out: list[dict] = []
    for start in range(0, int(episodes), int(n_envs)):
        n = min(int(n_envs), int(episodes) - start)
        env = MarineFormationVectorEnv(n, **options)
        obs, info = env.reset(seed=[seed + start + i for i in range(n)])
        steps = {"observations": [obs], "measurement": [info["measurement"]],
                 "expert_action": [info["expert_action"]], "actions": [], "rewards": [], "terminations": [],
                 "truncations": []}
        metrics = {k: np.full(n, np.nan) for k in EPISODE_METRICS}
        length = np.zeros(n, dtype=np.int64)
        running = np.ones(n, dtype=bool)
        while running.any():
            action = np.asarray(policy(obs, info), dtype=np.float32)
            obs, rew, term, trunc, info = env.step(action)
            for key, value in (("observations", obs), ("measurement", info["measurement"]),
                               ("expert_action", info["expert_action"]), ("actions", action), ("rewards", rew),
                               ("terminations", term), ("truncations", trunc)):
                steps[key].append(value)
            length[running] += 1
            ended = running & (term | trunc)
            for key in EPISODE_METRICS:
                if key in info:
                    metrics[key][ended] = info[key][ended]
            running &= ~ended
        env.close()
        arrays = {k: np.asarray(v) for k, v in steps.items()}
        for i in range(n):
            T = int(length[i])
            infos = {"measurement": arrays["measurement"][:T + 1, i].astype(np.float64),
                     "expert_action": arrays["expert_action"][:T + 1, i].astype(np.float32)}
            for key in EPISODE_METRICS:
                column = np.full(T + 1, np.nan)
                column[T] = metrics[key][i]
                infos[key] = column
            out.append({"observations": arrays["observations"][:T + 1, i], "actions": arrays["actions"][:T, i],
                        "rewards": arrays["rewards"][:T, i].astype(np.float64),
                        "terminations": arrays["terminations"][:T, i], "truncations": arrays["truncations"][:T, i],
                        "infos": infos, "seed": seed + start + i})
    return out


def reference_scores(options: dict, policy: Callable, episodes: int, seed: int = REFERENCE_SEED,
                     n_envs: int = 64) -> tuple[float, float]:
    """The mean episode return and the mean late formation RMS [m] of ``policy`` over ``episodes`` episodes from
    ``seed``."""
    played = rollouts(options, episodes, seed, policy, n_envs)
    return (float(np.mean([ep["rewards"].sum() for ep in played])),
            float(np.mean([ep["infos"]["formation_rms_settled"][-1] for ep in played])))


def noisy_expert(sigma: float, seed: int) -> Callable:
    """The expert with Gaussian action noise of standard deviation ``sigma`` (clipped to [-1, 1]): its
    labels stay clean in ``info["expert_action"]``, so a dataset shows the expert correcting perturbed
    states (DART: Laskey et al. 2017, *DART: noise injection for robust imitation learning*, CoRL)."""
    rng = np.random.default_rng(seed)

    def policy(obs, info):
        label = expert_policy(obs, info)
        return np.clip(label + sigma * rng.standard_normal(label.shape), -1.0, 1.0).astype(np.float32)

    return policy


def collect(scenario: str, controller: str, episodes: int, seed: int = 0, decision_dt: float = DECISION_DT,
            seconds: float = EPISODE_SECONDS, reference_episodes: int = 100, n_envs: int = 64,
            action_noise: float = 0.0) -> dict:
    """The dataset's episodes, its metadata and the collection rate (fleet transitions per second);
    ``action_noise`` > 0 plays :func:`noisy_expert` (the labels stay the expert's)."""
    from ._checks import number
    from .policies import BUILTIN

    if controller not in BUILTIN:
        raise ValueError(f"controller must be one of {list(BUILTIN)} (an in-loop controller), got {controller!r}")
    action_noise = number("action_noise", action_noise, 0.0)
    options = env_options(scenario, controller, decision_dt, seconds)
    start = time.perf_counter()
    policy = noisy_expert(action_noise, seed) if action_noise > 0 else expert_policy
    episodes_ = rollouts(options, episodes, seed, policy, n_envs)
    seconds_ = time.perf_counter() - start
    transitions = sum(len(ep["actions"]) for ep in episodes_)
    zero_return, zero_rms = reference_scores(options, zero_policy, reference_episodes, n_envs=n_envs)
    expert_return, expert_rms = reference_scores(options, expert_policy, reference_episodes, n_envs=n_envs)
    metadata = {
        "env_id": ENV_ID, "env_options": options, "controller": controller, "scenario": scenario,
        "episodes": len(episodes_), "transitions": transitions, "seed": seed, "action_noise": action_noise,
        "n_vessels": int(episodes_[0]["infos"]["expert_action"].shape[1]),
        "ref_min_score": zero_return, "ref_max_score": expert_return,
        # the benchmark's normalised score (marine_formation.benchmark.aggregate): the expert's late RMS over the
        # policy's, paired by seed; the means here let a user score a policy without rerunning the expert
        "ref_formation_rms_settled": expert_rms, "zero_action_formation_rms_settled": zero_rms,
        "normalised_score": "ref_formation_rms_settled / formation_rms_settled (1 = the expert, 0.5 = twice its "
                            "late error; zero thrust scores ref / zero_action_formation_rms_settled); paired by seed "
                            "in marine-formation benchmark's aggregate",
        "reference_episodes": reference_episodes, "reference_seed": REFERENCE_SEED,
        "author": AUTHOR, "code_permalink": code_permalink(),
        "layout": "one fleet per episode; observation (n_vessels * obs_dim,), action (n_vessels * 3,), vessels "
                  "stacked in order",
    }
    return {"episodes": episodes_, "metadata": metadata, "transitions_per_s": transitions / seconds_}


def write_npz(path, episodes: list[dict], metadata: dict) -> Path:
    """One npz: the episodes concatenated (``episode_starts`` indexes ``actions``; observations and infos have
    one more entry per episode) and the metadata as JSON."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fields = {k: np.concatenate([ep[k] for ep in episodes]) for k in
              ("observations", "actions", "rewards", "terminations", "truncations")}
    for key in episodes[0]["infos"]:
        fields[f"infos/{key}"] = np.concatenate([ep["infos"][key] for ep in episodes])
    fields["episode_starts"] = np.cumsum([0] + [len(ep["actions"]) for ep in episodes[:-1]])
    fields["seeds"] = np.array([ep["seed"] for ep in episodes])
    np.savez_compressed(path, metadata=json.dumps(metadata), **fields)
    return path


def read_npz(path) -> tuple[list[dict], dict]:
    """The episodes and metadata of :func:`write_npz`'s file."""
    with np.load(path, allow_pickle=False) as f:
        metadata = json.loads(str(f["metadata"]))
        starts = list(f["episode_starts"]) + [len(f["actions"])]
        info_keys = [k[len("infos/"):] for k in f.files if k.startswith("infos/")]
        data = {k: f[k] for k in f.files}
    episodes = []
    for k in range(len(starts) - 1):
        a, b = int(starts[k]), int(starts[k + 1])
        o = slice(a + k, b + k + 1)  # observations and infos carry the episode's last entry too
        episodes.append({"observations": data["observations"][o], "actions": data["actions"][a:b],
                         "rewards": data["rewards"][a:b], "terminations": data["terminations"][a:b],
                         "truncations": data["truncations"][a:b], "seed": int(data["seeds"][k]),
                         "infos": {key: data[f"infos/{key}"][o] for key in info_keys}})
    return episodes, metadata


def write_minari(dataset_id: str, episodes: list[dict], metadata: dict, description: str | None = None):
    """A Minari dataset (the ``datasets`` extra) with the env spec, an eval env spec, the reference scores,
    author and code permalink; returns the ``MinariDataset``."""
    import gymnasium as gym

    from .extras import require

    minari = require("minari", "datasets", "writing Minari datasets")
    from minari.data_collector.episode_buffer import EpisodeBuffer

    buffers = [EpisodeBuffer(id=k, seed=ep["seed"], observations=ep["observations"], actions=ep["actions"],
                             rewards=list(ep["rewards"]), terminations=list(ep["terminations"]),
                             truncations=list(ep["truncations"]), infos=ep["infos"])
               for k, ep in enumerate(episodes)]
    env = gym.make(metadata["env_id"], **metadata["env_options"])
    # the episode length stays one of the env's own options too (gym.make moves it to the spec alone)
    spec = dataclasses.replace(env.spec, kwargs={**env.spec.kwargs,
                                                 "max_episode_steps": metadata["env_options"]["max_episode_steps"]})
    try:
        return minari.create_dataset_from_buffers(
            dataset_id, buffers, env=spec, eval_env=spec,
            algorithm_name=f"{metadata['controller']} (marine_formation's in-loop expert, its labels played)",
            author=AUTHOR, code_permalink=metadata["code_permalink"], ref_min_score=metadata["ref_min_score"],
            ref_max_score=metadata["ref_max_score"],
            description=description or f"{metadata['controller']} on the {metadata['scenario']} scenario; "
                                       f"{metadata['layout']}",
        )
    finally:
        env.close()
