"""TorchRL (the ``torchrl`` extra, in its own venv; ``make test-torchrl``).

TorchRL's own spec checker on the grouped env and on the batched env, rollouts of both against the PettingZoo
env stepped directly (the batched env's resets in TorchRL's convention, its episode metrics and state), the
batched env against the PettingZoo wrapper on the same seeds,
the MAPPO and IPPO example for two tiny iterations, its export against TorchRL's deterministic action, the
from-scratch recipe's options (reward scaling, KL stop, linear rate, validation and the selected export),
the export scored by ``marine-formation benchmark``, and an expert dataset read by TorchRL's Minari replay.
"""

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from torchrl.envs.utils import ExplorationType, check_env_specs, set_exploration_type

import marine_formation
from compat.exports import base_and_export, without_name
from marine_formation.integrations import torchrl_batched_env, torchrl_env

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "baselines"))
import torchrl_ppo  # noqa: E402

SHORT = {"scenario": "nominal", "action_mode": "residual", "base_controller": "eso_dsc_robust",
         "max_episode_steps": 50}


@pytest.mark.parametrize("options", [dict(), dict(action_mode="residual", n_vessels=4, formation="diamond"),
                                     dict(scenario="dgps", return_state=True)], ids=["force", "residual4", "dgps"])
def test_torchrl_spec_checker(options):
    env = torchrl_env(seed=1, max_episode_steps=15, **options)
    check_env_specs(env)
    n = env.full_action_spec["vessels", "action"].shape[0]
    assert env.observation_spec["vessels", "observation"].shape[0] == n
    if options.get("return_state"):
        assert "state" in env.observation_spec.keys()


def test_rollout_is_the_pettingzoo_env_stepped_directly():
    """Same seed and actions: TorchRL's tensordicts carry the parallel env's observations and rewards, and the
    episode restarts after truncation (the episode-end infos are left out: PerStepInfos)."""
    actions = np.random.default_rng(0).uniform(-1, 1, (25, 3, 3)).astype(np.float32)
    env = torchrl_env(seed=7, max_episode_steps=20, action_mode="residual")
    td = env.reset()
    direct = marine_formation.parallel_env(max_episode_steps=20, action_mode="residual")
    direct.reset(seed=7)
    obs, _ = direct.reset()  # the wrapper resets once when built (torchrl_env's doc)
    for t in range(20):
        np.testing.assert_allclose(td["vessels", "observation"].numpy(), np.stack(list(obs.values())), atol=1e-6)
        td["vessels", "action"] = torch.as_tensor(actions[t])
        td = env.step(td)
        obs, rew, term, trunc, _ = direct.step({f"vessel_{i}": actions[t, i] for i in range(3)})
        np.testing.assert_allclose(td["next", "vessels", "reward"].numpy().ravel(), list(rew.values()), rtol=1e-6)
        assert bool(td["next", "done"]) == (all(term.values()) or all(trunc.values()))
        td = td["next"]
    assert bool(td["truncated"])


@pytest.mark.parametrize("options", [dict(), dict(action_mode="residual", n_vessels=4, formation="diamond"),
                                     dict(scenario="dgps", return_state=False),
                                     dict(scenario="traffic", observe_hazards=3)],
                         ids=["force", "residual4", "dgps", "hazards"])
def test_batched_env_passes_torchrls_spec_checker(options):
    env = torchrl_batched_env(3, seed=1, max_episode_steps=15, **options)
    check_env_specs(env)
    n = options.get("n_vessels", 3)
    assert env.batch_size == (3,) and env.observation_spec["vessels", "observation"].shape[:2] == (3, n)
    assert ("state" in env.observation_spec.keys()) == options.get("return_state", True)
    if "observe_hazards" in options:  # the hazard block, the hazards' state and the safety metrics
        assert env.observation_spec["vessels", "observation"].shape[2] == 18 + 15 * options["observe_hazards"]
        assert env.observation_spec["state"].shape[1] == 9 * 3 + 1 + 9 * 4
        assert "min_ship_clearance" in env.observation_spec["episode"].keys()


def _play_parallel(seed: int, actions: np.ndarray, steps: int, **options) -> list[dict]:
    """The parallel env from ``reset(seed)``, restarted with ``reset()`` after each episode: per step its
    observations, rewards, done, state and, at an episode end, its metrics."""
    env = marine_formation.parallel_env(**options)
    obs, _ = env.reset(seed=seed)
    out = []
    for t in range(steps):
        state = env.state()
        obs_t = np.stack(list(obs.values()))
        obs, rew, term, trunc, info = env.step({a: actions[t, i] for i, a in enumerate(env.agents)})
        done = all(term.values()) or all(trunc.values())
        out.append({"obs": obs_t, "state": state, "reward": np.array(list(rew.values())), "done": done,
                    "metrics": {k: info["vessel_0"][k] for k in ("formation_rms_settled", "effort")} if done else None})
        if done:
            obs, _ = env.reset()
    return out


def test_batched_env_is_the_pettingzoo_env_fleet_by_fleet_through_its_resets():
    """Fleet f seeded s + f: the parallel env seeded s + f, step for step, over two episodes (TorchRL's
    ``step_and_maybe_reset`` resets each fleet as its episode ends), with the episode metrics and the state."""
    options = dict(max_episode_steps=12, action_mode="residual", scenario="rtk")
    F, steps = 3, 30
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, F, 3, 3)).astype(np.float32)
    env = torchrl_batched_env(F, seed=11, **options)
    td = env.reset()
    batched = []
    for t in range(steps):
        td["vessels", "action"] = torch.as_tensor(actions[t])
        batched.append(td.clone())
        td_step, td = env.step_and_maybe_reset(td)
        batched[-1]["next"] = td_step["next"].clone()
    for f in range(F):
        direct = _play_parallel(11 + f, actions[:, f], steps, **options)
        for t, (b, d) in enumerate(zip(batched, direct)):
            np.testing.assert_allclose(b["vessels", "observation"][f].numpy(), d["obs"], atol=1e-6, err_msg=f"{f} {t}")
            np.testing.assert_allclose(b["state"][f].numpy(), d["state"], atol=1e-6)
            np.testing.assert_allclose(b["next", "vessels", "reward"][f].numpy().ravel(), d["reward"], rtol=1e-6)
            assert bool(b["next", "done"][f]) == d["done"] and bool(b["next", "vessels", "done"][f].all()) == d["done"]
            if d["done"]:
                for k, v in d["metrics"].items():
                    assert float(b["next", "episode", k][f]) == pytest.approx(v, rel=1e-6)
    assert sum(bool(b["next", "done"][0]) for b in batched) == 2


def test_batched_env_plays_the_wrappers_episodes_on_the_same_seed():
    """The PettingZoo wrapper seeded s resets once when built, so its first episode is the parallel env's second
    from reset(seed=s), started without a step in between (a step draws sensor noise from the generator): fleet 0
    of the batched env seeded s and reset twice plays it, to the same numbers."""
    options = dict(max_episode_steps=10, action_mode="residual")
    actions = np.random.default_rng(3).uniform(-1, 1, (10, 3, 3)).astype(np.float32)
    wrapper = torchrl_env(seed=5, **options)
    batched = torchrl_batched_env(2, seed=5, **options)
    batched.reset()
    td = batched.reset()
    w = wrapper.reset()
    for t in range(10):
        np.testing.assert_allclose(td["vessels", "observation"][0].numpy(), w["vessels", "observation"].numpy(),
                                   atol=1e-6)
        td["vessels", "action"] = torch.as_tensor(np.stack([actions[t], actions[t]]))
        w["vessels", "action"] = torch.as_tensor(actions[t])
        step, td = batched.step_and_maybe_reset(td)
        w = wrapper.step(w)
        np.testing.assert_allclose(step["next", "vessels", "reward"][0].numpy(), w["next", "vessels", "reward"].numpy(),
                                   rtol=1e-6)
        w = w["next"]


@pytest.fixture(scope="module", params=["central", "local"], ids=["mappo", "ippo"])
def trained(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("torchrl") / f"torchrl_{request.param}"
    rc = torchrl_ppo.main(["--iterations", "2", "--fleets", "4", "--frames", "100", "--minibatch", "50", "--epochs", "2",
                           "--critic", request.param, "--no-start-at-base",  # a random start: actions far from zero
                           "--env-options", json.dumps(SHORT), "--out", str(out)])
    assert rc == 0
    return out


def test_training_writes_progress_checkpoint_and_export(trained):
    rows = (trained / "progress.csv").read_text().splitlines()
    assert rows[0].startswith("iteration,frames,vessel_frames,reward_mean,episodes,late_rms") and len(rows) == 3
    # 4 fleets x 25 steps of 50-step episodes: the second iteration ends each fleet's first episode
    assert [r.split(",")[4] for r in rows[1:]] == ["0", "4"]
    state = torch.load(trained / "checkpoint.pt", weights_only=False)
    assert {"policy", "critic", "optimiser", "args"} <= set(state)
    meta = json.loads((trained / "export" / "policy.json").read_text())
    assert meta["env"] == SHORT and set(meta["agents"].values()) == {"shared.pt2"}


def test_export_is_torchrls_deterministic_action(trained):
    state = torch.load(trained / "checkpoint.pt", weights_only=False)
    env = torchrl_env(seed=0, max_episode_steps=20, **{k: v for k, v in SHORT.items() if k != "max_episode_steps"})
    args = torchrl_ppo.parse_args(["--critic", state["args"]["critic"]])
    policy, _, _ = torchrl_ppo.build(env, args)
    policy.load_state_dict(state["policy"])
    td = env.reset()
    td["vessels", "observation"] = torch.as_tensor(np.random.default_rng(1).uniform(-3, 3, (3, 21)), dtype=torch.float32)
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        expected = policy(td.clone())["vessels", "action"]
    exported = torch.export.load(str(trained / "export" / "shared.pt2")).module()
    np.testing.assert_allclose(exported(td["vessels", "observation"]).detach().numpy(), expected.numpy(), atol=1e-6)


def test_benchmark_scores_the_export(trained):
    records = base_and_export(trained / "export")
    assert [r["controller"] for r in records] == ["eso_dsc_robust", trained.name]
    assert all(np.isfinite(r["formation_rms"]) for r in records)


def test_compatibility_table_row_is_this_venv():
    from compatibility import check

    check("TorchRL", "torchrl", "tensordict")
    check("Gymnasium", "gymnasium")
    check("PettingZoo", "pettingzoo")


def test_a_residual_policy_starts_at_its_base(tmp_path):
    """Zero mean at the start: with a zero learning rate the export is exactly the zero action, and the
    benchmark scores it as the base controller to the bit."""
    out = tmp_path / "start"
    torchrl_ppo.main(["--iterations", "1", "--fleets", "2", "--frames", "50", "--minibatch", "50", "--epochs", "1", "--lr", "0",
                      "--env-options", json.dumps(SHORT), "--out", str(out)])
    obs = torch.as_tensor(np.random.default_rng(2).uniform(-3, 3, (8, 21)), dtype=torch.float32)
    assert torch.equal(torch.export.load(str(out / "export" / "shared.pt2")).module()(obs), torch.zeros(8, 3))
    base, exported = base_and_export(out / "export")
    assert without_name(base) == without_name(exported)


FORCE = {"scenario": "nominal", "action_mode": "force", "decision_dt": 2.0, "max_episode_steps": 20}


def scratch_run(out, *extra):
    assert torchrl_ppo.main(["--iterations", "3", "--fleets", "2", "--frames", "40", "--minibatch", "10", "--epochs", "3",
                             "--env-options", json.dumps(FORCE), "--out", str(out), *extra]) == 0
    rows = (out / "progress.csv").read_text().splitlines()
    header = rows[0].split(",")
    return [dict(zip(header, r.split(","))) for r in rows[1:]]


def test_the_from_scratch_options(tmp_path):
    """A force-mode start explores with the asked std on every observation; the linear rate falls to zero over
    the iterations; without a KL bound every minibatch steps, with a tiny one an iteration stops at the first
    minibatch whose KL exceeds 1.5 x the bound; the selected export is the validation's lowest late RMS, and
    train.py's validation of the exported program gives the same score again."""
    free = scratch_run(tmp_path / "free", "--lr-schedule", "linear", "--log-std-init", "-1.5")
    assert float(free[0]["action_std"]) == pytest.approx(np.exp(-1.5), rel=1e-6)
    assert [float(r["lr"]) for r in free] == pytest.approx([3e-4, 2e-4, 1e-4])
    assert [int(r["updates"]) for r in free] == [3 * 4] * 3
    bounded = scratch_run(tmp_path / "kl", "--target-kl", "1e-7", "--norm-reward", "--eval-every", "2",
                          "--eval-seeds", "1")
    assert all(int(r["updates"]) < 12 for r in bounded) and all(float(r["kl_max"]) > 1.5e-7 for r in bounded)
    validation = (tmp_path / "kl" / "validation.csv").read_text().splitlines()
    scores = {int(r.split(",")[0]): float(r.split(",")[-1]) for r in validation[1:]}
    assert sorted(scores) == [2, 3]  # every --eval-every iterations, and the last
    meta = json.loads((tmp_path / "kl" / "best" / "policy.json").read_text())
    assert meta["selected_at"] == min(scores, key=scores.get)
    assert json.loads((tmp_path / "kl" / "run.json").read_text())["selected_at"] == meta["selected_at"]
    from marine_formation.policies import resolve

    assert resolve(f"export:{tmp_path / 'kl' / 'best'}", trust=True).name == "kl"  # named after its run
    from train import validate

    program = torch.export.load(str(tmp_path / "kl" / "best" / "shared.pt2")).module()

    class Exported:
        def predict(self, obs, deterministic=True):
            return program(torch.as_tensor(obs, dtype=torch.float32)).detach().numpy(), None

    again = validate(Exported(), {k: v for k, v in FORCE.items() if k != "max_episode_steps"}, 1, 40.0)
    assert again["formation_rms_settled"] == pytest.approx(meta["validation"]["formation_rms_settled"], rel=1e-5)
    state = torch.load(tmp_path / "kl" / "checkpoint.pt", weights_only=False)
    assert state["reward_scaler"]["count"] > 1 and state["reward_scaler"]["var"] > 0


def test_a_state_independent_scale_is_one_std_per_channel_that_training_moves(tmp_path):
    """--scale parameter: the std is exp(log_std_init) on every observation and vessel at the start (SB3's
    log_std), the network's outputs are the mean alone, and PPO's updates move the parameter."""
    args = torchrl_ppo.parse_args(["--fleets", "2", "--scale", "parameter", "--log-std-init", "-1.5"])
    env = torchrl_batched_env(2, seed=0, **FORCE)
    policy, _, _ = torchrl_ppo.build(env, args)
    torchrl_ppo.init_last_layer(policy, -1.5, zero_mean=False)
    td = env.reset()
    td["vessels", "observation"] = torch.randn_like(td["vessels", "observation"]) * 3
    scale = policy(td)["vessels", "scale"]
    assert scale.shape == (2, 3, 3) and torch.allclose(scale, torch.full_like(scale, np.exp(-1.5)))
    run = scratch_run(tmp_path / "param", "--scale", "parameter", "--log-std-init", "-1.5")
    assert float(run[0]["action_std"]) == pytest.approx(np.exp(-1.5), rel=1e-6)
    state = torch.load(tmp_path / "param" / "checkpoint.pt", weights_only=False)["policy"]
    (key,) = [k for k in state if k.endswith("state_independent_scale")]
    assert not torch.allclose(state[key], torch.full((3,), -1.5))
    program = torch.export.load(str(tmp_path / "param" / "export" / "shared.pt2")).module()
    assert program(torch.zeros(4, td["vessels", "observation"].shape[-1])).shape == (4, 3)


def test_the_kl_estimate_is_the_closed_form_kl_of_a_shifted_mean():
    """SB3's estimator (torchrl_ppo.approx_kl) on actions sampled by the policy: zero against itself, and with every
    pre-tanh mean shifted by d at the same std s the KL of the Gaussians, 3 d^2 / (2 s^2) per vessel (the tanh
    is a bijection, so it leaves the KL unchanged)."""
    from torchrl.collectors import Collector

    torch.manual_seed(0)
    args = torchrl_ppo.parse_args(["--fleets", "2", "--frames", "2000"])
    env = torchrl_batched_env(2, seed=0, **FORCE)
    policy, _, _ = torchrl_ppo.build(env, args)
    torchrl_ppo.init_last_layer(policy, -2.0, zero_mean=False)
    batch = next(iter(Collector(env, policy, frames_per_batch=2000, total_frames=2000))).reshape(-1)
    assert abs(torchrl_ppo.approx_kl(policy, batch)) < 1e-5
    params = policy.module[0].module[0].params
    with torch.no_grad():
        params[max(params.keys(), key=int), "bias"][:3] += 0.02
    assert torchrl_ppo.approx_kl(policy, batch) == pytest.approx(3 * 0.02**2 / (2 * np.exp(-4.0)), rel=0.1)
    # Schulman's (r - 1) - log r is never negative, on any sample: small minibatches cannot cross zero (the mean
    # log-ratio, TorchRL's kl_approx, does)
    assert min(torchrl_ppo.approx_kl(policy, batch[k:k + 5]) for k in range(0, 2000, 5)) >= 0.0


def test_torchrl_reads_a_minari_dataset_of_the_expert(tmp_path, monkeypatch):
    """``marine-formation dataset``'s Minari format through TorchRL's ``MinariExperienceReplay``."""
    from torchrl.data.datasets import MinariExperienceReplay

    from marine_formation.datasets import collect, write_minari

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    data = collect("rtk", "eso_dsc_robust", 2, seed=5, seconds=30.0, reference_episodes=1, n_envs=2)
    write_minari("marine_formation/rtk-torchrl-v0", data["episodes"], data["metadata"])
    replay = MinariExperienceReplay("marine_formation/rtk-torchrl-v0", batch_size=16, load_from_local_minari=True,
                                    root=str(tmp_path / "torchrl"))
    batch = replay.sample()
    assert batch["observation"].shape == (16, 54) and batch["action"].shape == (16, 9)
    assert torch.isfinite(batch["next", "reward"]).all()
