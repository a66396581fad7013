"""RLlib on Ray (the ``rllib`` extra, in its own venv: ray pins gymnasium==1.2.2; ``make test-rllib``).

RLlib's own env checker on the wrapped env, one PPO iteration with two env runners through
``baselines/rllib_ppo.py``, the exported policy (torch.export) against the RLModule restored from the
checkpoint by RLlib, and the export scored by ``marine-formation benchmark``.
"""

import contextlib
import json
import os
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from ray.rllib.core.rl_module.rl_module import RLModule
from ray.rllib.utils.pre_checks.env import check_multiagent_environments

import marine_formation
from compat.exports import base_and_export, without_name
from marine_formation.integrations import rllib_env

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "baselines"))
import rllib_ppo  # noqa: E402

SHORT = {"scenario": "nominal", "action_mode": "residual", "base_controller": "eso_dsc_robust",
         "max_episode_steps": 50}


def test_rllib_checker_accepts_the_wrapped_env():
    env = rllib_env({"n_vessels": 3, "max_episode_steps": 20})
    check_multiagent_environments(env)
    obs, _ = env.reset(seed=3)
    assert set(obs) == {"vessel_0", "vessel_1", "vessel_2"}
    direct, _ = marine_formation.parallel_env(n_vessels=3, max_episode_steps=20).reset(seed=3)
    for agent in obs:
        np.testing.assert_array_equal(obs[agent], direct[agent])
    for _ in range(20):
        obs, rew, term, trunc, info = env.step({a: np.zeros(3, np.float32) for a in env.agents})
    assert trunc["__all__"] and not term["__all__"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("rllib") / "ppo_smoke"
    rc = rllib_ppo.main(["--iterations", "1", "--num-env-runners", "2", "--batch", "200", "--minibatch", "100",
                         "--epochs", "2", "--no-start-at-base",  # a random start: actions far from zero
                         "--env-options", json.dumps(SHORT), "--out", str(out)])
    assert rc == 0
    return out


def test_one_iteration_with_two_env_runners_writes_checkpoint_progress_and_export(trained):
    progress = (trained / "progress.csv").read_text().splitlines()
    assert progress[0].startswith("iteration,env_steps") and len(progress) == 2
    assert float(progress[1].split(",")[1]) >= 200  # env steps sampled by the two runners
    assert (trained / "checkpoint" / "rllib_checkpoint.json").exists()
    meta = json.loads((trained / "export" / "policy.json").read_text())
    assert meta["env"] == SHORT and meta["agents"] == dict.fromkeys(["vessel_0", "vessel_1", "vessel_2"], "shared.pt2")


def test_export_is_the_checkpointed_modules_mean_action(trained):
    """The exported program against RLlib's own module restored from the checkpoint."""
    module = RLModule.from_checkpoint(trained / "checkpoint" / "learner_group" / "learner" / "rl_module" / "shared")
    exported = torch.export.load(str(trained / "export" / "shared.pt2")).module()
    obs = torch.as_tensor(np.random.default_rng(0).uniform(-2, 2, (16, 21)), dtype=torch.float32)
    with torch.no_grad():
        mean = module.forward_inference({"obs": obs})["action_dist_inputs"][:, :3].clamp(-1, 1)
        np.testing.assert_allclose(exported(obs).numpy(), mean.numpy(), rtol=0, atol=1e-6)


def test_benchmark_scores_the_export(trained):
    records = base_and_export(trained / "export")
    assert [r["controller"] for r in records] == ["eso_dsc_robust", "ppo_smoke"]
    assert all(np.isfinite(r["formation_rms"]) for r in records)
    assert records[0]["formation_rms"] != records[1]["formation_rms"]  # the residual acts


def test_per_vessel_policies_start_at_their_base(tmp_path):
    """One policy per vessel, each starting with a zero mean: with a zero learning rate the export is exactly
    the zero action, and the benchmark scores it as the base controller to the bit."""
    out = tmp_path / "per_vessel"
    rllib_ppo.main(["--iterations", "1", "--num-env-runners", "0", "--policy", "per-vessel", "--batch", "100",
                    "--minibatch", "50", "--epochs", "1", "--lr", "0", "--env-options", json.dumps(SHORT),
                    "--out", str(out)])
    meta = json.loads((out / "export" / "policy.json").read_text())
    assert meta["agents"] == {f"vessel_{i}": f"vessel_{i}.pt2" for i in range(3)}
    obs = torch.as_tensor(np.random.default_rng(2).uniform(-3, 3, (8, 21)), dtype=torch.float32)
    for i in range(3):
        assert torch.equal(torch.export.load(str(out / "export" / f"vessel_{i}.pt2")).module()(obs), torch.zeros(8, 3))
    base, exported = base_and_export(out / "export")
    assert without_name(base) == without_name(exported)


@pytest.mark.parametrize("env,policy", [("vessels", "shared"), ("fleets", "shared"), ("fleets", "per-vessel")])
def test_the_vectorised_formulations_start_at_their_base(tmp_path, env, policy):
    """RLlib's single-agent runner over a native vector env of 2 fleets (--env vessels: every vessel a sub-env;
    --env fleets: every fleet a sub-env, one policy network shared over the vessel axis or one per vessel):
    progress counts vessel steps, and with a zero learning rate every exported policy is the zero action and the
    export scores as the base controller to the bit."""
    out = tmp_path / env
    assert rllib_ppo.main(["--env", env, "--policy", policy, "--iterations", "1", "--num-env-runners", "0",
                           "--envs-per-runner", "2", "--batch", "120", "--minibatch", "60", "--epochs", "1", "--lr",
                           "0", "--env-options", json.dumps(SHORT), "--out", str(out)]) == 0
    header, row = (out / "progress.csv").read_text().splitlines()[:2]
    assert header.startswith("iteration,env_steps,vessel_steps") and float(row.split(",")[2]) >= 120
    meta = json.loads((out / "export" / "policy.json").read_text())
    files = {f"vessel_{i}": "shared.pt2" if policy == "shared" else f"vessel_{i}.pt2" for i in range(3)}
    assert meta["agents"] == files and meta["formulation"] == env
    obs = torch.as_tensor(np.random.default_rng(4).uniform(-3, 3, (8, 21)), dtype=torch.float32)
    for file in set(files.values()):
        assert torch.equal(torch.export.load(str(out / "export" / file)).module()(obs), torch.zeros(8, 3))
    base, exported = base_and_export(out / "export")
    assert without_name(base) == without_name(exported)


def test_a_force_mode_start_is_small_and_each_vessels_own(tmp_path):
    """From scratch (force mode) the heads start as SB3's action head: orthogonal rows of norm 0.01 and no bias,
    so with a zero learning rate each export's action is at most 0.01 x |hidden| <= 0.08 (64 tanh units), not
    zero, and one vessel's network differs from another's."""
    out = tmp_path / "force"
    force = {k: v for k, v in SHORT.items() if k != "base_controller"} | {"action_mode": "force"}
    assert rllib_ppo.main(["--env", "fleets", "--policy", "per-vessel", "--iterations", "1", "--num-env-runners", "0",
                           "--envs-per-runner", "2", "--batch", "120", "--minibatch", "60", "--epochs", "1", "--lr",
                           "0", "--env-options", json.dumps(force), "--out", str(out)]) == 0
    meta = json.loads((out / "export" / "policy.json").read_text())
    obs = torch.as_tensor(np.random.default_rng(5).uniform(-3, 3, (8, meta["obs_dim"])), dtype=torch.float32)
    actions = [torch.export.load(str(out / "export" / f"vessel_{i}.pt2")).module()(obs) for i in range(3)]
    for a in actions:
        assert 0 < a.abs().max() <= 0.08
    assert not torch.allclose(actions[0], actions[1])


def test_the_vessels_formulation_refuses_per_vessel_policies():
    with pytest.raises(SystemExit):  # one sub-env a vessel: every vessel is the same RLlib agent
        rllib_ppo.parse_args(["--env", "vessels", "--policy", "per-vessel"])


def test_per_vessel_fleet_policies_train_apart_and_export_each_vessels_network(tmp_path):
    """With one network per vessel and a learning rate, one PPO iteration moves each vessel's policy by its own
    gradient: the three exports differ, and each is its vessel's network's clipped mean in the final checkpoint."""
    out = tmp_path / "per_vessel_fleets"
    assert rllib_ppo.main(["--env", "fleets", "--policy", "per-vessel", "--iterations", "1", "--num-env-runners",
                           "0", "--envs-per-runner", "2", "--batch", "240", "--minibatch", "60", "--epochs", "2",
                           "--lr", "1e-2", "--env-options", json.dumps(SHORT), "--out", str(out)]) == 0
    module = RLModule.from_checkpoint(out / "checkpoint" / "learner_group" / "learner" / "rl_module" / "default_policy")
    obs = torch.as_tensor(np.random.default_rng(6).uniform(-3, 3, (8, 21)), dtype=torch.float32)
    actions = [torch.export.load(str(out / "export" / f"vessel_{i}.pt2")).module()(obs) for i in range(3)]
    with torch.no_grad():
        for i in range(3):
            torch.testing.assert_close(actions[i], module.vessel_network(i)(obs)[:, :3].clamp(-1, 1))
    assert not torch.equal(actions[0], actions[1]) and not torch.equal(actions[1], actions[2])
    assert all(a.abs().max() > 0 for a in actions)  # trained away from the zero start


@pytest.mark.parametrize("share", [True, False])
def test_the_fleet_module_gives_each_vessel_its_networks_output_on_its_own_observation(share):
    """FleetModule's fleet action distribution: vessel i's means and log stds are its network's outputs on vessel
    i's observation (one network for all, or one each); the critic reads the whole fleet."""
    import gymnasium as gym

    from marine_formation.rllib_modules import FleetModule

    module = FleetModule(observation_space=gym.spaces.Box(-10, 10, (63,)), action_space=gym.spaces.Box(-1, 1, (9,)),
                         model_config={"n_vessels": 3, "fcnet_hiddens": [16], "share_policy": share})
    obs = torch.as_tensor(np.random.default_rng(5).normal(size=(4, 63)), dtype=torch.float32)
    with torch.no_grad():
        out = module.forward_inference({"obs": obs})["action_dist_inputs"]
        for i in range(3):
            own = module.vessel_network(i)(obs[:, 21 * i:21 * (i + 1)])
            torch.testing.assert_close(out[:, 3 * i:3 * i + 3], own[:, :3])
            torch.testing.assert_close(out[:, 9 + 3 * i:9 + 3 * i + 3], own[:, 3:])
        assert module.compute_values({"obs": obs}).shape == (4,)
    networks = {id(module.vessel_network(i)) for i in range(3)}
    assert len(networks) == (1 if share else 3)
    with pytest.raises(ValueError, match="do not split"):
        FleetModule(observation_space=gym.spaces.Box(-10, 10, (62,)), action_space=gym.spaces.Box(-1, 1, (9,)),
                    model_config={"n_vessels": 3})


def test_bad_options_fail_before_ray_starts(tmp_path):
    with pytest.raises(ValueError, match="n_vessels"):
        rllib_ppo.main(["--env-options", '{"n_vessels": 0}', "--out", str(tmp_path)])
    with pytest.raises(SystemExit):
        rllib_ppo.main(["--num-env-runners", "-1"])


def test_training_and_benchmark_on_a_started_ray_cluster(tmp_path):
    """docs/libraries.md's cluster recipe on this machine: ``ray start --head``, then training with ``--address`` and
    the benchmark's ``--ray ADDRESS`` as separate clients of that cluster."""
    import socket
    import subprocess

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    ray_cli = str(Path(sys.executable).with_name("ray"))
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    # --block and a session of its own: the teardown stops this cluster alone (``ray stop`` would stop every Ray
    # on the machine, a training run's included); a temp dir of its own: its address file (``ray_current_cluster``,
    # which a later ``ray.init()`` without an address would join) never lands in the machine's /tmp/ray
    temp = tempfile.mkdtemp(prefix="ray", dir="/tmp")  # short: Ray's socket paths must fit in 107 characters
    head = subprocess.Popen([ray_cli, "start", "--head", "--block", "--node-ip-address", "127.0.0.1", "--port",
                             str(port), "--num-cpus", "3", "--include-dashboard", "false", "--disable-usage-stats",
                             "--temp-dir", temp], env=env, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        address = f"127.0.0.1:{port}"
        for _ in range(120):  # up to a minute for the head to answer
            if subprocess.run([ray_cli, "status", "--address", address], capture_output=True, env=env).returncode == 0:
                break
            assert head.poll() is None, "ray start --head exited"
            time.sleep(0.5)
        out = tmp_path / "cluster"
        code = ("import sys; sys.path.insert(0, 'baselines'); import rllib_ppo; "
                f"sys.exit(rllib_ppo.main(['--address', '{address}', '--iterations', '1', '--num-env-runners', '2', "
                f"'--batch', '100', '--minibatch', '50', '--epochs', '1', '--env-options', '{json.dumps(SHORT)}', "
                f"'--out', '{out}']))")
        subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT, env=env, timeout=300)
        bench = tmp_path / "bench"
        subprocess.run([str(Path(sys.executable).with_name("marine-formation")), "benchmark", "--ray", address,
                        "--scenarios", "nominal", "--controllers", f"eso_dsc_robust,export:{out / 'export'}",
                        "--trust-policy-files", "--seeds", "2", "--seconds", "20", "--out", str(bench)],
                       check=True, cwd=ROOT, env=env, timeout=300, capture_output=True)
        rows = json.loads((bench / "results.json").read_text())["records"]
        assert sorted({r["controller"] for r in rows}) == ["cluster", "eso_dsc_robust"] and len(rows) == 4
    finally:
        head.terminate()  # ray start --block stops the processes it started
        try:
            head.wait(timeout=60)
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(head.pid, signal.SIGKILL)  # whatever of the session is left
            shutil.rmtree(temp, ignore_errors=True)


def test_compatibility_table_rows_are_this_venv():
    from compatibility import check

    check("RLlib (`ray[rllib]`)", "ray")
    check("Gymnasium (ray's pin)", "gymnasium")
    check("PettingZoo", "pettingzoo")
