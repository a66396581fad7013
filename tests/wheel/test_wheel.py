"""The distribution as a user meets it: ``python -m build`` makes an sdist and a wheel that ``twine check`` passes;
in a fresh virtual environment outside the clone the wheel installs, and ``marine-formation reproduce``,
``gymnasium.make("MarineFormation-v5")`` and a policy of the zoo work from it alone, on the kernels it ships
(nothing is compiled).

Run by ``make test-wheel`` (CI: beside the main suite). ``WHEEL_PINS`` (the Makefile's) pins the libraries as the
other suites do; torch is the CPU build, installed first.
"""

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TORCH = os.environ.get("TORCH", "torch==2.13.0")
PINS = os.environ.get("WHEEL_PINS", "").split()

SMOKE = """
import gymnasium as gym
import numpy as np
import marine_formation
from marine_formation import zoo

assert "site-packages" in marine_formation.__file__, marine_formation.__file__
env = gym.make("MarineFormation-v5")
obs, _ = env.reset(seed=0)
obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
assert np.isfinite(obs).all() and not terminated
policy = zoo.load("ppo_shared_residual_nominal", seed=0)
fleet = policy.make_env()
action, _ = policy.predict(fleet.reset(seed=10_000)[0])
assert action.shape == fleet.action_space.shape and np.isfinite(action).all()
print("smoke ok", marine_formation.__version__, len(zoo.names()), "families")
"""


def _run(*cmd, cwd=None, env=None):
    out = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=1200)
    assert out.returncode == 0, f"{' '.join(map(str, cmd))}\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
    return out.stdout


@pytest.fixture(scope="module")
def built():
    with tempfile.TemporaryDirectory(prefix="marine-formation-wheel-") as tmp:
        dist, tree = Path(tmp) / "dist", Path(tmp) / "tree"
        # built from a copy of the working tree: the build writes build/ and egg-info where it runs, beside a main
        # suite running from the editable install
        shutil.copytree(ROOT, tree, ignore=shutil.ignore_patterns(".git", ".venv*", "build", "dist", "site", "results",
                                                                   "runs", "__pycache__", "*.egg-info", ".cache"))
        # both from the tree (not the wheel from the sdist): the wheel's build then copies the clone's shipped
        # kernels where they were built for these sources (setup.py, precompile --reuse) instead of compiling them
        _run(sys.executable, "-m", "build", "--sdist", "--wheel", "--outdir", dist, tree)
        yield Path(tmp), sorted(dist.glob("*.whl")), sorted(dist.glob("*.tar.gz"))


def test_build_makes_an_sdist_and_a_wheel_that_twine_passes(built):
    _, wheels, sdists = built
    assert len(wheels) == 1 and len(sdists) == 1
    assert "PASSED" in _run(sys.executable, "-m", "twine", "check", *wheels, *sdists)


def test_the_wheel_installs_outside_the_clone_and_runs_the_main_job_and_a_zoo_policy(built):
    tmp, wheels, _ = built
    venv = tmp / "venv"
    _run(sys.executable, "-m", "venv", venv)
    pip = [venv / "bin" / "python", "-m", "pip", "install", "-q"]
    _run(*pip, TORCH)
    _run(*pip, f"{wheels[0]}[rl,plot]", *PINS)
    # a new user's: no numba cache of theirs (an empty folder), so every kernel comes from the wheel
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MARINE_FORMATION_KERNELS")}
    env["NUMBA_CACHE_DIR"] = str(tmp / "numba-cache")
    out = tmp / "reproduction"
    printed = _run(venv / "bin" / "marine-formation", "reproduce", "--out", out, "--no-progress", cwd=tmp, env=env)
    assert (out / "metrics.md").exists() and len(list(out.glob("fig*.png"))) == 9
    assert "| formation_test | eso_dsc | fleet | 0.0424 | 0.0679 |" in (out / "metrics.md").read_text(), printed
    assert "smoke ok 1.0.0" in _run(venv / "bin" / "python", "-c", SMOKE, cwd=tmp, env=env)
    compiled = [p.name for p in (tmp / "numba-cache").rglob("*") if p.is_file()]
    assert compiled == [], f"kernels the wheel did not ship were compiled: {compiled}"
