"""TorchRL (the ``torchrl`` extra, in its own venv; ``make test-torchrl``).

TorchRL's own spec checker on the grouped env, a rollout against the PettingZoo env stepped directly,
the MAPPO and IPPO example for two tiny iterations, its export against TorchRL's deterministic action,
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
from marine_formation.integrations import torchrl_env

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


@pytest.fixture(scope="module", params=["central", "local"], ids=["mappo", "ippo"])
def trained(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("torchrl") / f"torchrl_{request.param}"
    rc = torchrl_ppo.main(["--iterations", "2", "--frames", "100", "--minibatch", "50", "--epochs", "2",
                           "--critic", request.param, "--no-start-at-base",  # a random start: actions far from zero
                           "--env-options", json.dumps(SHORT), "--out", str(out)])
    assert rc == 0
    return out


def test_training_writes_progress_checkpoint_and_export(trained):
    rows = (trained / "progress.csv").read_text().splitlines()
    assert rows[0].startswith("iteration,frames,reward_mean") and len(rows) == 3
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
    torchrl_ppo.main(["--iterations", "1", "--frames", "50", "--minibatch", "50", "--epochs", "1", "--lr", "0",
                      "--env-options", json.dumps(SHORT), "--out", str(out)])
    obs = torch.as_tensor(np.random.default_rng(2).uniform(-3, 3, (8, 21)), dtype=torch.float32)
    assert torch.equal(torch.export.load(str(out / "export" / "shared.pt2")).module()(obs), torch.zeros(8, 3))
    base, exported = base_and_export(out / "export")
    assert without_name(base) == without_name(exported)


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
