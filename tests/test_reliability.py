"""Reliability: no NaN leaks, copies that continue bit-identically, read-only installs, bounded memory,
clear errors, and property-based sweeps over configurations and actions."""

import copy
import os
import pickle
import resource
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import marine_formation
from marine_formation.envs.config import FormationConfig
from marine_formation.envs.sb3 import SharedPolicyVecEnv
from marine_formation.envs.task import FormationTask


def _finite_outputs(obs, rewards, infos, state):
    arrays = [np.asarray(v, dtype=float) for v in obs.values()] + [np.asarray(list(rewards.values()))]
    for d in infos.values():
        arrays += [np.asarray(v, dtype=float) for v in d.values()]
    arrays.append(state)
    return all(np.isfinite(a).all() for a in arrays)


def test_a_diverging_configuration_ends_the_episode_with_finite_outputs():
    # the printed K_D = 6.5e4 with no saturation diverges (docs/reproduction.md); the first release returned NaN
    env = marine_formation.parallel_env(action_mode="residual", expert_gains="paper", thrust_limit=None)
    obs, infos = env.reset(seed=0)
    for _ in range(200):
        obs, rewards, term, trunc, infos = env.step({a: np.zeros(3) for a in env.agents})
        assert _finite_outputs(obs, rewards, infos, env.state())
        if any(term.values()):
            break
    assert all(term.values()) and infos["vessel_0"]["diverged"]
    assert all(env.observation_space(a).contains(o) for a, o in obs.items())


def test_sb3_receives_finite_rewards_from_a_diverging_fleet():
    venv = SharedPolicyVecEnv(n_fleets=2, action_mode="residual", expert_gains="paper", thrust_limit=None)
    venv.seed(0)
    obs = venv.reset()
    for _ in range(200):
        obs, rewards, dones, infos = venv.step(np.zeros((6, 3)))
        assert np.isfinite(obs).all() and np.isfinite(rewards).all()
        if dones.all():
            break
    # terminated (not truncated), and the fleets were reset in the same step as SB3 expects
    assert dones.all() and not any(info["TimeLimit.truncated"] for info in infos)
    assert all(np.isfinite(info["terminal_observation"]).all() for info in infos)


def _views():
    return {
        "parallel": lambda: marine_formation.parallel_env(measurement_noise=(0.1, 0.001, 0.01, 0.0001)),
        "residual": lambda: marine_formation.parallel_env(action_mode="residual", thrust_rate_limit=(1e5, 1e5, 1e6)),
        "gym": lambda: gym.make("MarineFormationResidual-v5").unwrapped,
        "vector": lambda: gym.make_vec("MarineFormation-v5", num_envs=3, measurement_noise=(0.1, 0, 0, 0)),
        "sb3": lambda: SharedPolicyVecEnv(n_fleets=2, action_mode="residual"),
    }


def _step(env, k):
    rng = np.random.default_rng(k)
    if isinstance(env, SharedPolicyVecEnv):
        return env.step(rng.uniform(-1, 1, (env.num_envs, 3)))[0]
    if hasattr(env, "possible_agents"):
        return env.step({a: rng.uniform(-1, 1, 3) for a in env.agents})[0]
    return env.step(rng.uniform(-1, 1, env.action_space.shape))[0]


def _reset(env):
    if isinstance(env, SharedPolicyVecEnv):
        env.seed(4)
        return env.reset()
    return env.reset(seed=4)


@pytest.mark.parametrize("view", sorted(_views()))
@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_a_copied_env_continues_bit_identically(view, how):
    env = _views()[view]()
    _reset(env)
    for k in range(3):
        _step(env, k)
    twin = copy.deepcopy(env) if how == "deepcopy" else pickle.loads(pickle.dumps(env))
    for k in range(3, 12):
        a, b = _step(env, k), _step(twin, k)
        if isinstance(a, dict):
            assert all(np.array_equal(a[key], b[key]) for key in a)
        else:
            assert np.array_equal(a, b)
    assert np.array_equal(env.unwrapped.task.sim.eta if hasattr(env, "unwrapped") else env.task.sim.eta,
                          twin.unwrapped.task.sim.eta if hasattr(twin, "unwrapped") else twin.task.sim.eta)
    assert not np.shares_memory(env.task.sim.state.eta if hasattr(env, "task") else env.unwrapped.task.sim.state.eta,
                                twin.task.sim.state.eta if hasattr(twin, "task") else twin.unwrapped.task.sim.state.eta)


@pytest.mark.parametrize("make", [
    lambda: marine_formation.parallel_env(),
    lambda: gym.make("MarineFormation-v5").unwrapped,
    lambda: gym.make_vec("MarineFormation-v5", num_envs=2),
    lambda: SharedPolicyVecEnv(n_fleets=1),
])
def test_stepping_before_reset_is_a_clear_error(make):
    env = make()
    with pytest.raises(RuntimeError, match="reset"):
        if isinstance(env, SharedPolicyVecEnv):
            env.step(np.zeros((env.num_envs, 3)))
        elif hasattr(env, "possible_agents"):
            env.step({a: np.zeros(3) for a in env.possible_agents})
        else:
            env.step(np.zeros(env.action_space.shape))


def test_numpy_integer_seeds_are_accepted_and_equal_python_ints():
    a, b = marine_formation.parallel_env(), marine_formation.parallel_env()
    assert np.array_equal(a.reset(seed=np.int64(7))[0]["vessel_1"], b.reset(seed=7)[0]["vessel_1"])
    g = gym.make("MarineFormation-v5")
    assert np.array_equal(g.reset(seed=np.uint32(7))[0], gym.make("MarineFormation-v5").reset(seed=7)[0])
    v = gym.make_vec("MarineFormation-v5", num_envs=2)
    assert np.array_equal(v.reset(seed=np.int32(7))[0], gym.make_vec("MarineFormation-v5", num_envs=2).reset(seed=7)[0])
    with pytest.raises(ValueError, match="seed"):
        a.reset(seed=-1)


@pytest.mark.parametrize("kwargs, name", [
    ({"team_reward": "yes"}, "team_reward"),
    ({"max_episode_steps": float("nan")}, "max_episode_steps"),
    ({"max_episode_steps": 10.5}, "max_episode_steps"),
    ({"n_neighbours": True}, "n_neighbours"),
    ({"n_vessels": "3"}, "n_vessels"),
    ({"residual_gain": "big"}, "residual_gain"),
    ({"spacing": float("inf")}, "spacing"),
    ({"thrust_time_constant": (1.0, -1.0, 1.0)}, "thrust_time_constant"),
    ({"base_controller": "mpc"}, "base_controller"),
    ({"decision_dt": "0.5"}, "decision_dt"),
    ({"reward_weights": {"effort": float("nan")}}, "effort"),
])
def test_options_of_the_wrong_type_fail_at_construction_naming_the_option(kwargs, name):
    with pytest.raises(ValueError, match=name):
        marine_formation.parallel_env(**kwargs)


def test_memory_is_bounded_in_simulated_time():
    """10^6 s of simulated time (past the episode length) must not grow memory."""
    config = FormationConfig(physics_dt=0.5, control_dt=0.5, decision_dt=50.0, max_episode_steps=10)
    task = FormationTask(config, n_envs=1)
    task.reset(None, [np.random.default_rng(0)])
    zero = np.zeros((1, 3, 3))
    for _ in range(2000):  # 10^5 s: past the shared table, into the per-env windows
        task.step(zero)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for _ in range(18000):  # to 10^6 s
        task.step(zero)
    grown_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert task.sim.state.t[0] == pytest.approx(1e6)
    assert grown_kib < 20_000  # the first release grew to 3.4 GB here
    slot = task.slots().eta[0]
    assert np.allclose(slot, config.resolved.mission.reference(task.sim.state.t[0]).eta, atol=1e-6)


def _run_python(code: str, env: dict, isolated: bool = False) -> subprocess.CompletedProcess:
    """``isolated``: no .pth files (-S), so an editable install cannot shadow ``PYTHONPATH``."""
    flags = ["-S"] if isolated else []
    # run from a neutral folder: "-c" puts the working directory first on sys.path
    return subprocess.run([sys.executable, *flags, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          env=env, timeout=600, cwd=env.get("TMPDIR", os.path.sep))


def test_import_and_stepping_work_when_the_package_folder_and_home_are_read_only(tmp_path):
    """A container run as a non-root user: neither the package's __pycache__ nor $HOME/.cache can be written.
    Made unwritable for any user, root included, by putting a file where each folder would be."""
    import shutil

    site = tmp_path / "site"
    shutil.copytree(os.path.dirname(marine_formation.__file__), site / "marine_formation",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for folder, _, _ in os.walk(site / "marine_formation"):
        (Path(folder) / "__pycache__").write_text("not a folder")
    (tmp_path / "home").write_text("not a folder")
    (tmp_path / "tmp").mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    # the kernel compiled, not loaded from the copy's shipped kernels: the cache folder is what is under test
    env.update(HOME=str(tmp_path / "home"), XDG_CACHE_HOME=str(tmp_path / "home" / ".cache"),
               MARINE_FORMATION_KERNELS="generic",
               PYTHONPATH=os.pathsep.join([str(site), sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]),
               TMPDIR=str(tmp_path / "tmp"), PYTHONDONTWRITEBYTECODE="1")
    # the simulator's kernel stands for all: one compiled and cached there is the behaviour under test (an env's
    # whole loop would compile for 20 s more and show nothing else)
    code = """
        import numpy as np, marine_formation as mf
        sim = mf.Simulator(n_envs=1, n_vessels=2, dt=0.1); sim.reset(rngs=[np.random.default_rng(0)])
        sim.step(np.zeros((1, 2, 3)), 5)
        print("ok", mf.__file__, float(sim.eta[0, 0, 0]))
    """
    res = _run_python(code, env, isolated=True)
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stdout.startswith("ok " + str(site)), res.stdout
    warnings = [line for line in res.stderr.splitlines() if "RuntimeWarning" in line]
    assert len(warnings) == 1 and "NUMBA_CACHE_DIR" in warnings[0], res.stderr[-3000:]
    cached = list((tmp_path / "tmp").glob("marine_formation-numba-cache-*/**/*.nbi"))
    assert cached, "the kernels were cached in the fallback folder"


def test_a_cold_kernel_cache_is_announced_in_one_line_and_a_warm_one_or_shipped_kernels_are_silent(tmp_path):
    step = "import marine_formation as mf; mf.parallel_env().reset(seed=0)"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), MARINE_FORMATION_KERNELS="generic")
    res = _run_python(step, env)  # compiles into the cache, said once for all its kernels
    assert res.returncode == 0, res.stderr[-2000:]
    lines = [line for line in res.stderr.splitlines() if "compiling" in line]
    assert len(lines) == 1 and "once" in lines[0]
    warm = _run_python(step, env)
    assert warm.returncode == 0 and "compiling" not in warm.stderr, warm.stderr[-2000:]
    shipped = _run_python(step, dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "empty")))
    assert shipped.returncode == 0 and "compiling" not in shipped.stderr, shipped.stderr[-2000:]


configurations = st.fixed_dictionaries({
    "n_vessels": st.integers(1, 4),
    "action_mode": st.sampled_from(["force", "residual"]),
    "base_controller": st.sampled_from(["eso_dsc", "dsc_no_eso", "pd"]),
    "expert_gains": st.sampled_from(["default", "paper"]),
    "thrust_limit": st.sampled_from(["model", None]),
    "measurement_noise": st.sampled_from([(0, 0, 0, 0), (0.5, 0.01, 0.05, 0.001), (100.0, 3.0, 10.0, 1.0)]),
    "thrust_rate_limit": st.sampled_from([None, (1e4, 1e4, 1e5)]),
    "thrust_time_constant": st.sampled_from([None, (10.0, 10.0, 5.0)]),
    "disturbance": st.sampled_from(["none", "paper", "default"]),
    "decision_dt": st.sampled_from([0.1, 0.5, 2.0]),
})


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(config=configurations, scale=st.sampled_from([0.0, 1.0, 1e3, 1e300]), seed=st.integers(0, 2**16))
def test_no_configuration_or_action_lets_nan_out(config, scale, seed):
    if config["action_mode"] == "force" and config["thrust_limit"] is None:
        config["thrust_limit"] = "model"
    if config["action_mode"] == "force":  # options a force env would refuse as having no effect
        del config["base_controller"], config["expert_gains"]
    elif config["base_controller"] == "pd":
        del config["expert_gains"]
    env = marine_formation.parallel_env(max_episode_steps=15, **config)
    rng = np.random.default_rng(seed)
    obs, infos = env.reset(seed=seed)
    assert _finite_outputs(obs, {}, infos, env.state())
    while env.agents:
        actions = {a: rng.uniform(-1, 1, 3) * scale for a in env.agents}
        obs, rewards, term, trunc, infos = env.step(actions)
        assert _finite_outputs(obs, rewards, infos, env.state())
        assert all(env.observation_space(a).contains(o) for a, o in obs.items())
        assert not (any(term.values()) and any(trunc.values()))


@pytest.mark.parametrize("plant", ["another owner", "open permissions", "symlink", "a file"])
def test_a_cache_folder_planted_by_another_user_is_never_trusted(tmp_path, plant):
    """Numba unpickles its cache index: the temporary-directory fallback must be this user's private folder."""
    from marine_formation._jit import _uid, private_cache_folder

    expected = tmp_path / f"marine_formation-numba-cache-{_uid()}"
    elsewhere = tmp_path / "attacker"
    elsewhere.mkdir(mode=0o777)
    (elsewhere / "planted.nbi").write_bytes(b"a pickle that must not be read")
    if plant == "another owner":
        expected.mkdir(mode=0o700)
        if os.getuid() != 0:
            pytest.skip("chown to another user needs root (CI runs as root)")
        os.chown(expected, 65534, 65534)  # nobody
    elif plant == "open permissions":
        expected.mkdir()
        os.chmod(expected, 0o777)
    elif plant == "symlink":
        expected.symlink_to(elsewhere, target_is_directory=True)
    else:
        expected.write_text("not a folder")
    folder, shared = private_cache_folder(tmp_path)
    assert not shared and folder != expected and folder.parent == tmp_path
    st = os.lstat(folder)
    assert st.st_uid == os.getuid() and st.st_mode & 0o777 == 0o700 and not list(folder.iterdir())


def test_the_cache_fallback_is_made_private_and_reused(tmp_path):
    from marine_formation._jit import private_cache_folder

    first, shared = private_cache_folder(tmp_path)
    assert shared and os.lstat(first).st_mode & 0o777 == 0o700
    assert private_cache_folder(tmp_path) == (first, True)  # the next process finds its own folder again
