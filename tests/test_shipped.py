"""The shipped kernels (marine_formation/_shipped.py): a new process with an empty numba cache loads every kernel it
needs from the package, compiles nothing, and gets the results of kernels compiled on the spot, and of kernels
loaded from numba's cache, bit for bit; a shipped file is unpickled only if its bytes have the SHA-256 the build
recorded."""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import subprocess
import sys
import textwrap

import pytest

from marine_formation import _shipped
from marine_formation.precompile import reusable

# every stage of the loop in force mode and in residual mode over both controller types (ESO + DSC, PD), through
# the Gymnasium views, and the reproduction's recorded runner; the digest of observations, rewards and states
EPISODES = textwrap.dedent("""
    import hashlib, json, sys
    import gymnasium as gym
    import numpy as np
    import marine_formation as mf
    from marine_formation.envs import outputs

    digest = hashlib.sha256()
    for env_id, options, seed in (("MarineFormation-v5", {"scenario": "hard"}, 11),
                                  ("MarineFormationResidual-v5", {"scenario": "nominal"}, 2),
                                  ("MarineFormationResidual-v5", {"scenario": "rtk", "base_controller": "pd"}, 12),
                                  ("MarineVesselTracking-v5", {"scenario": "moderate_sea"}, 3),
                                  # where an earlier release measured a last-bit difference (docs/architecture.md)
                                  ("MarineFormationResidual-v5", {"base_controller": "dsc_no_eso"}, 10_000)):
        env = gym.make(env_id, max_episode_steps=40, **options)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(40):
            obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
            digest.update(np.asarray(obs, np.float64).tobytes()); digest.update(np.float64(reward).tobytes())
            if terminated or truncated:
                break
        digest.update(env.unwrapped.task.sim.state.eta.tobytes())
    import dataclasses
    from marine_formation.reproduce import run_scenario
    from marine_formation.scenarios import paper_formation_test
    from marine_formation.metrics import formation_metrics
    scenario = dataclasses.replace(paper_formation_test(), duration=20.0)
    r = run_scenario(scenario, "pd")  # as the reproduction runs and scores it
    digest.update(r.eta.tobytes())
    metrics = formation_metrics(r.t, r.eta, r.eta_ref, r.tau, r.tau_max, settle_after=5.0)
    digest.update(np.asarray(metrics["pos_rms"], np.float64).tobytes())
    stats = outputs.task_step.stats
    json.dump({"digest": digest.hexdigest(), "hits": sum(stats.cache_hits.values()),
               "misses": sum(stats.cache_misses.values())}, sys.stdout)
""")


def _run(code: str, cache, **env) -> subprocess.CompletedProcess:
    environ = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES")}
    environ.update(NUMBA_CACHE_DIR=str(cache), **env)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=environ, timeout=900,
                         cwd=str(cache.parent))
    assert res.returncode == 0, res.stderr[-3000:]
    return res


def _files(folder):
    return sorted(p.name for p in folder.rglob("*") if p.is_file())


def test_the_package_ships_its_kernels_for_its_sources():
    """``make setup`` and the wheel's build write them (python -m marine_formation.precompile)."""
    manifest = _shipped.manifest()
    assert manifest is not None, ("no shipped kernels for this numba: run `python -m marine_formation.precompile` "
                                  "(make setup does)")
    assert reusable(_shipped.FOLDER), "the shipped kernels are stale or damaged: run the command again"
    assert manifest["cpu"] == "generic" and len(manifest["files"]) > 50


def test_shipped_compiled_and_cached_kernels_give_the_same_results_to_the_bit(tmp_path):
    """Three new processes, each with no kernel of its own cached: one loads the shipped kernels and compiles
    nothing; one ignores them and compiles every kernel here (for the same generic CPU), caching them; one loads
    what that one cached."""
    assert _shipped.manifest() is not None, "run `python -m marine_formation.precompile`"
    for name in ("shipped", "compiled"):
        (tmp_path / name).mkdir()
    shipped = _run(EPISODES, tmp_path / "shipped")
    assert "compiling" not in shipped.stderr, shipped.stderr[-2000:]
    assert _files(tmp_path / "shipped") == [], "a kernel was compiled and cached: the build missed a variant"
    loaded = json.loads(shipped.stdout)
    assert loaded["hits"] >= 2 and loaded["misses"] == 0

    compiled = _run(EPISODES, tmp_path / "compiled", MARINE_FORMATION_KERNELS="generic")
    assert "compiling" in compiled.stderr  # the first-use notice: nothing was shipped for this process
    on_the_spot = json.loads(compiled.stdout)
    assert on_the_spot["misses"] >= 2 and on_the_spot["hits"] == 0

    cached = json.loads(_run(EPISODES, tmp_path / "compiled", MARINE_FORMATION_KERNELS="generic").stdout)
    assert cached["hits"] >= 2 and cached["misses"] == 0
    assert on_the_spot["digest"] == loaded["digest"] == cached["digest"]


@pytest.fixture
def shipped_folder(tmp_path, monkeypatch):
    """A shipped folder of the test's own, with a manifest this numba accepts."""
    import numba

    folder = tmp_path / "_kernels"
    folder.mkdir()

    def write_manifest(files):
        (folder / "manifest.json").write_text(json.dumps({"format": 1, "numba": numba.__version__, "cpu": "generic",
                                                          "sources": {}, "files": files}))
        _shipped.manifest.cache_clear()

    monkeypatch.setattr(_shipped, "FOLDER", folder)
    monkeypatch.setattr(_shipped, "MANIFEST", folder / "manifest.json")
    yield folder, write_manifest
    _shipped.manifest.cache_clear()


class _Planted:
    """Unpickling this runs code: what a planted cache file would do."""

    def __reduce__(self):
        return (exec, ("import builtins; builtins.PLANTED = True",))


def test_a_shipped_file_is_read_only_with_the_hash_its_build_recorded(shipped_folder):
    import builtins

    folder, write_manifest = shipped_folder
    good, bad, unlisted = folder / "a.nbc", folder / "b.nbc", folder / "c.nbc"
    good.write_bytes(pickle.dumps(("kernel",)))
    bad.write_bytes(pickle.dumps(_Planted()))
    unlisted.write_bytes(pickle.dumps(_Planted()))
    write_manifest({"a.nbc": hashlib.sha256(good.read_bytes()).hexdigest(),
                    "b.nbc": hashlib.sha256(b"what the build wrote").hexdigest()})
    assert _shipped.verified_bytes(good) == good.read_bytes()
    with pytest.warns(RuntimeWarning, match="does not match the SHA-256"):
        assert _shipped.verified_bytes(bad) is None
    assert _shipped.verified_bytes(unlisted) is None
    assert _shipped.verified_bytes(folder.parent / "outside.nbc") is None

    file = _shipped._ShippedFile(str(folder), "b", source_stamp=b"stamp")
    os.replace(bad, folder / "b.nbi")  # an index planted under a listed name with other bytes
    write_manifest({"b.nbi": hashlib.sha256(b"what the build wrote").hexdigest()})
    with pytest.warns(RuntimeWarning):
        assert file.load(("any key",)) is None
    with pytest.raises(AssertionError, match="never written"):
        file.save(("key",), b"data")
    assert not getattr(builtins, "PLANTED", False)


def test_a_manifest_of_another_numba_or_format_ships_nothing(shipped_folder):
    folder, write_manifest = shipped_folder
    write_manifest({})
    assert _shipped.manifest() is not None
    data = json.loads((folder / "manifest.json").read_text())
    for change in ({"numba": "0.0.1"}, {"format": 99}, {"files": []}):
        (folder / "manifest.json").write_text(json.dumps({**data, **change}))
        _shipped.manifest.cache_clear()
        assert _shipped.manifest() is None, change
    (folder / "manifest.json").write_text("{not json")
    _shipped.manifest.cache_clear()
    assert _shipped.manifest() is None


def test_an_unknown_kernel_source_is_refused_naming_the_choices(tmp_path):
    environ = dict(os.environ, MARINE_FORMATION_KERNELS="fast")
    res = subprocess.run([sys.executable, "-c", "import marine_formation"], capture_output=True, text=True,
                         env=environ, cwd=str(tmp_path))
    assert res.returncode != 0
    assert "MARINE_FORMATION_KERNELS must be one of shipped, generic, compile" in res.stderr and "'fast'" in res.stderr
