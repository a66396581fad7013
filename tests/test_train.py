"""The training CLI: a tiny run writes its logs, curve, config and checkpoints, which the benchmark scores;
a zero-initialised residual is exactly its base controller."""

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "baselines"))

import train  # noqa: E402

from marine_formation.benchmark import BenchmarkConfig, run  # noqa: E402

TINY = ["--episode-seconds", "20", "--eval-seeds", "2", "--fleets", "2", "--quiet"]


def test_a_tiny_run_writes_logs_curve_config_and_checkpoints(tmp_path):
    out = tmp_path / "run"
    train.train(train.parse(["--algo", "ppo", "--scenario", "rtk", "--timesteps", "128", "--eval-every", "64",
                             "--out", str(out), *TINY]))
    for name in ("model.zip", "model.json", "best_model.zip", "best_model.json", "progress.csv", "validation.csv",
                 "curve.png", "summary.json"):
        assert (out / name).stat().st_size > 0, name
    config = json.loads((out / "best_model.json").read_text())
    assert config["env"] == {"scenario": "rtk", "action_mode": "residual", "decision_dt": 0.5,
                             "base_controller": "eso_dsc_robust", "residual_gain": 0.2}
    assert config["timesteps"] == 128 and "wall_s" in json.loads((out / "model.json").read_text())
    rows = list(csv.DictReader(open(out / "validation.csv")))
    assert [int(r["timesteps"]) for r in rows][0] == 0 and len(rows) >= 3
    with open(out / "progress.csv") as f:
        assert "validation/formation_rms_settled" in f.readline()
    assert list(out.glob("events.out.tfevents.*"))  # TensorBoard (the rl extra brings it)
    scored = run(BenchmarkConfig(("rtk",), (f"sb3:{out / 'best_model.zip'}",), seeds=1, seconds=20.0), quiet=True)
    assert scored["records"][0]["controller"] == "run"  # named after the run folder


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_a_zero_initialised_residual_is_exactly_its_base(tmp_path, algo):
    out = tmp_path / algo
    train.train(train.parse(["--algo", algo, "--scenario", "dgps", "--base", "eso_dsc_robust", "--timesteps", "0",
                             "--out", str(out), *TINY]))
    config = BenchmarkConfig(("dgps",), ("eso_dsc_robust", f"sb3:{out / 'model.zip'}"), seeds=2, seconds=30.0)
    records = run(config, quiet=True)["records"]
    base = [r for r in records if r["controller"] == "eso_dsc_robust"]
    learned = [r for r in records if r["controller"] == algo]
    for a, b in zip(base, learned):
        assert {k: v for k, v in a.items() if k != "controller"} == {k: v for k, v in b.items() if k != "controller"}


def test_observation_normalisation_is_saved_and_applied_as_vecnormalize_does(tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from marine_formation.policies import ObservationNormalizer, resolve

    out = tmp_path / "norm"
    train.train(train.parse(["--algo", "ppo", "--mode", "force", "--scenario", "nominal", "--norm-obs",
                             "--timesteps", "128", "--eval-every", "64", "--out", str(out), *TINY]))
    meta = json.loads((out / "model.json").read_text())
    assert meta["norm_obs"] and meta["norm_reward"]
    stats = meta["observation_normalization"]
    norm = ObservationNormalizer.from_json(stats, len(stats["mean"]), "test")
    assert np.all(norm.var > 0) and np.any(norm.mean != 0)  # running statistics, not the initial ones
    # SB3's own transform with the same statistics
    import gymnasium as gym

    space = gym.spaces.Box(-10, 10, (len(stats["mean"]),), np.float32)
    dummy = type("E", (gym.Env,), {"observation_space": space, "action_space": gym.spaces.Box(-1, 1, (3,)),
                                   "reset": lambda self, **k: (space.sample(), {}),
                                   "step": lambda self, a: (space.sample(), 0.0, False, False, {})})
    vn = VecNormalize(DummyVecEnv([dummy]), norm_reward=False, clip_obs=norm.clip, epsilon=norm.epsilon)
    vn.obs_rms.mean, vn.obs_rms.var = norm.mean, norm.var
    obs = np.random.default_rng(0).uniform(-3, 3, (5, space.shape[0])).astype(np.float32)
    assert np.allclose(norm(obs), vn.normalize_obs(obs), atol=1e-6)
    # the benchmark's sb3: spec wraps the model with it
    spec = resolve(f"sb3:{out / 'model.zip'}")
    env = gym.make("MarineFormation-v5", **{k: v for k, v in spec.env_options.items() if k != "scenario"})
    policy = spec.build(env)
    assert policy.normalizer is not None and np.array_equal(policy.normalizer.mean, norm.mean)


def test_horizon_sets_the_discount_per_decision_step():
    assert train.parse(["--horizon", "200", "--decision-dt", "2"]).discount == pytest.approx(0.99)
    assert train.parse(["--horizon", "50"]).discount == pytest.approx(0.99)
    assert train.parse([]).discount == 0.99
    with pytest.raises(SystemExit):
        train.parse(["--horizon", "50", "--gamma", "0.9"])


def test_ppo_rollout_minibatch_and_epochs_are_the_flags(tmp_path):
    """The comparison recipe's PPO settings reach SB3 (read back from the saved model), and bad ones fail."""
    from stable_baselines3 import PPO

    out = tmp_path / "recipe"
    train.train(train.parse(["--algo", "ppo", "--scenario", "nominal", "--timesteps", "96", "--eval-every", "96",
                             "--n-steps", "8", "--batch-size", "24", "--epochs", "2", "--out", str(out), *TINY]))
    model = PPO.load(out / "model.zip", device="cpu")
    assert (model.n_steps, model.batch_size, model.n_epochs) == (8, 24, 2)
    for flag in ("--n-steps", "--batch-size", "--epochs"):
        with pytest.raises(SystemExit):
            train.parse([flag, "0"])


def test_also_trains_fleets_of_another_size_beside_the_mixture_and_validates_them(tmp_path):
    out = tmp_path / "also"
    summary = train.train(train.parse(["--algo", "ppo", "--scenario", "nominal,rtk", "--also", "fleet10:1",
                                       "--timesteps", "64", "--eval-every", "64", "--out", str(out), *TINY]))
    config = json.loads((out / "model.json").read_text())
    assert config["also"] == ["fleet10:1"] and config["env"]["scenario"] == "nominal,rtk"
    base = summary["base"]
    members = [base[f"rms/{name}"] for name in ("nominal", "rtk", "fleet10")]
    assert base["formation_rms_settled"] == pytest.approx(np.exp(np.mean(np.log(members))))
    # fleet10's validation is the benchmark's own episode of it (seed 9000, the same 20 s)
    alone = train.validate(None, {**config["env"], "scenario": "fleet10"}, 2, 20.0)
    assert alone["formation_rms_settled"] == pytest.approx(base["rms/fleet10"])


@pytest.mark.parametrize("bad", ["fleet10", "fleet10:0", "atlantis:1"])
def test_also_names_a_scenario_and_a_positive_fleet_count(bad, capsys):
    with pytest.raises(SystemExit):
        train.parse(["--also", bad])
    assert "--also" in capsys.readouterr().err


def test_start_average_fits_the_policy_mean_to_the_average_of_the_base_commands(tmp_path):
    """``--start-average K``: before PPO, the policy's mean is the residual that averages the base's last K sway and
    yaw commands (``marine_formation.policies.MovingAverage``), checked on observations of episodes it did not fit."""
    from stable_baselines3 import PPO

    from marine_formation.policies import MovingAverage

    import gymnasium as gym

    out = tmp_path / "average"
    options = '{"observe_base_history": 3}'
    train.train(train.parse(["--algo", "ppo", "--scenario", "hard", "--timesteps", "0", "--start-average", "4",
                             "--env-options", options, "--out", str(out), *TINY]))
    model = PPO.load(out / "model.zip", device="cpu")
    env = gym.make("MarineFormationResidual-v5", scenario="hard", base_controller="eso_dsc_robust",
                   observe_base_history=3, max_episode_steps=80)
    obs, _ = env.reset(seed=123)
    average = MovingAverage(env, 4)
    errors, scale = [], []
    for _ in range(80):
        want, _ = average.predict(obs)
        got, _ = model.predict(obs.reshape(3, -1), deterministic=True)
        errors.append(got.reshape(-1) - want)
        scale.append(want)
        obs, _, terminated, truncated, _ = env.step(want)
        if terminated or truncated:
            break
    errors, scale = np.array(errors).reshape(-1, 3), np.array(scale).reshape(-1, 3)
    assert np.sqrt((errors[:, 1:] ** 2).mean()) < 0.25 * np.sqrt((scale[:, 1:] ** 2).mean())
    assert np.abs(errors[:, 0]).max() < 0.1  # surge: left to the base


def test_start_average_on_a_scenario_fits_the_average_there_and_the_base_elsewhere(tmp_path):
    """``--start-average-on hard`` over a mixture: the fit's target is the average on ``hard``'s episodes and zero
    (the base's command) on ``nominal``'s, which the policy tells apart from its observation (hard's slow
    thrusters lag the command): it applies most of the average on one and little of it on the other; here with
    ``--start-average-balance`` weighting the steps and a 32-unit actor (``--policy-width``)."""
    from stable_baselines3 import PPO

    out = tmp_path / "gated"
    train.train(train.parse(["--algo", "ppo", "--scenario", "nominal,hard", "--timesteps", "0", "--start-average",
                             "4", "--start-average-on", "hard", "--start-average-steps", "120",
                             "--start-average-balance", "0.5", "--policy-width", "32", "--env-options",
                             '{"observe_base_history": 3, "observe_thrust_history": 2}', "--out", str(out),
                             *TINY[:-1], "--fleets", "6", "--quiet"]))
    fit = json.loads((out / "model.json").read_text())["start_fit"]
    assert set(fit["share_of_average"]) == {"nominal", "hard"}
    assert fit["share_of_average"]["hard"] > 0.6
    assert abs(fit["share_of_average"]["nominal"]) < 0.3
    assert fit["wall_s"] > 0
    actor = PPO.load(out / "model.zip", device="cpu").policy.mlp_extractor.policy_net
    assert [layer.out_features for layer in actor if hasattr(layer, "out_features")] == [32, 32]


@pytest.mark.parametrize("bad", [["--start-average", "4"], ["--start-average", "4", "--env-options",
                                                              '{"observe_base_history": 2}'],
                                 ["--start-average", "2", "--mode", "force", "--env-options",
                                  '{"observe_base_history": 2}']])
def test_start_average_needs_the_history_it_averages(bad, capsys):
    with pytest.raises(SystemExit):
        train.parse(["--algo", "ppo", "--scenario", "hard", *bad])
    assert "--start-average" in capsys.readouterr().err


@pytest.mark.parametrize("bad", [["--start-average-on", "hard"],  # without --start-average
                                 ["--start-average", "4", "--start-average-on", "rough_sea"],  # not trained on
                                 ["--start-average", "4", "--start-average-balance", "0.5"],  # balance without on
                                 ["--start-average", "4", "--start-average-on", "hard", "--start-average-balance",
                                  "-1"]])
def test_start_average_on_names_scenarios_trained_on(bad, capsys):
    history = ["--env-options", '{"observe_base_history": 3}']
    with pytest.raises(SystemExit):
        train.parse(["--algo", "ppo", "--scenario", "nominal,hard", "--also", "fleet10:1", *history, *bad])
    err = capsys.readouterr().err
    assert "--start-average-on" in err and "'fleet10'" in err or "--start-average-balance" in err


def test_policy_width_is_checked(capsys):
    with pytest.raises(SystemExit):
        train.parse(["--algo", "sac", "--policy-width", "128"])
    assert "--policy-width" in capsys.readouterr().err


def test_critic_warmup_keeps_the_policy_until_its_step_then_lets_it_learn(tmp_path):
    out = tmp_path / "warm"
    train.train(train.parse(["--algo", "ppo", "--scenario", "rtk", "--timesteps", "288", "--n-steps", "16",
                             "--batch-size", "48", "--critic-warmup", "150", "--eval-every", "1000", "--out",
                             str(out), *TINY]))
    rows = [r for r in csv.DictReader(open(out / "progress.csv")) if r.get("train/approx_kl")]
    # SB3 logs an update at the next rollout's end: the first two of three (at 96 timesteps, the critic alone; 192)
    assert len(rows) == 2
    first, second = rows
    assert float(first["train/approx_kl"]) == 0.0 and float(first["train/clip_fraction"]) == 0.0
    assert float(first["train/value_loss"]) > 0.0
    assert float(second["train/approx_kl"]) > 0.0


@pytest.mark.parametrize("bad", [["--learning-rate", "0"], ["--learning-rate", "-1e-4"],
                                 ["--critic-warmup", "500", "--timesteps", "100"],
                                 ["--critic-warmup", "10", "--algo", "sac"]])
def test_learning_rate_and_critic_warmup_are_checked(bad, capsys):
    with pytest.raises(SystemExit):
        train.parse(["--scenario", "hard", *bad])
    err = capsys.readouterr().err
    assert bad[0] in err


# ------------------------------------------------------------------------------------------------ recipes
def _shipped_recipes():
    from marine_formation.zoo import POLICY_ROOT

    return sorted(POLICY_ROOT.glob("*/recipe.toml"))


def test_every_shipped_folder_holds_its_recipe_and_each_round_trips_field_by_field():
    import dataclasses
    import shlex

    from recipe import Recipe

    files = _shipped_recipes()
    from marine_formation.zoo import POLICY_ROOT

    assert len(files) == len([p for p in POLICY_ROOT.iterdir() if p.is_dir()])
    trained = 0
    for path in files:
        text = path.read_text()
        if 'script = "baselines/train.py"' not in text:
            continue
        recipe = Recipe.from_toml(text)
        meta = json.loads((path.parent / "best_model.json").read_text())
        again = {"toml": Recipe.from_toml(recipe.to_toml()), "cli": Recipe.from_args(recipe.to_args()),
                 "the shipped command": Recipe.from_args(shlex.split(meta["command"])[2:])}
        for how, other in again.items():
            for f in dataclasses.fields(Recipe):
                assert getattr(other, f.name) == getattr(recipe, f.name), (path.parent.name, how, f.name)
        trained += 1
    assert trained >= 15


def test_ladder_rungs_are_recipes():
    import ladder
    from recipe import Recipe

    for name, rung in ladder.RUNGS.items():
        recipe = rung.recipe_for(3, Path("runs") / name)
        assert isinstance(recipe, Recipe) and recipe.seed == 3 and recipe.scenario == rung.scenario
        assert Recipe.from_args(rung.train_args(3, Path("runs") / name)) == recipe


def test_train_reruns_a_shipped_recipe_on_a_tiny_budget(tmp_path):
    """``train.py --recipe FILE`` with a budget's flags beside it: the run's own recipe.toml is the shipped one but
    for exactly those flags."""
    import dataclasses

    from recipe import Recipe
    from marine_formation.zoo import POLICY_ROOT

    shipped = POLICY_ROOT / "ppo_shared_residual_nominal_s0" / "recipe.toml"
    out = tmp_path / "rerun"
    budget = {"timesteps": 64, "eval_every": 64, "eval_seeds": 1, "episode_seconds": 10.0, "fleets": 1,
              "n_steps": 32, "batch_size": 32, "epochs": 1, "out": str(out), "quiet": True}
    flags = Recipe(**budget).to_args()
    summary = train.main(["--recipe", str(shipped), *flags])
    assert np.isfinite(summary["last"]["formation_rms_settled"])
    original, rerun = Recipe.from_toml(shipped.read_text()), Recipe.from_toml((out / "recipe.toml").read_text())
    changed = {f.name for f in dataclasses.fields(Recipe) if getattr(original, f.name) != getattr(rerun, f.name)}
    assert changed == {k for k, v in budget.items() if getattr(original, k) != v}
    assert all(getattr(rerun, k) == v for k, v in budget.items())
    assert json.loads((out / "model.json").read_text())["command"] == rerun.command()
