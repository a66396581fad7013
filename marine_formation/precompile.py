"""Compile the kernels a user meets and ship them with the package (``marine_formation/_shipped.py``).

    python -m marine_formation.precompile            # into marine_formation/_kernels (make setup runs it)
    python -m marine_formation.precompile --out DIR  # elsewhere (the wheel's build: setup.py)

Nothing is done where the folder already holds kernels of this numba for these sources (``--force`` compiles
anyway). Otherwise one new process compiles, for numba's ``generic`` CPU and into an empty cache folder of its own, every variant of
:func:`exercise`; its cache files are then copied under the package's layout with a manifest of their SHA-256.
``--reuse DIR`` copies DIR instead where its manifest was built for the same numba and these very sources (the
wheel's build reuses the clone's). About a minute on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from numba.core.caching import _CacheLocator

from ._shipped import package_sources, sha256

PACKAGE = Path(__file__).resolve().parent


def exercise() -> None:
    """Build, reset and step what a user builds first: every env id through ``gymnasium.make`` (default
    wrappers), the parallel env in force mode and in residual mode over every built-in controller on every
    scenario of the suite, the vector env, the AEC env, the runner of the paper's scenarios (recorded, as the
    reproduction runs them) and the exported
    numpy functions of the dynamics."""
    import dataclasses

    import gymnasium as gym
    import numpy as np

    import marine_formation as mf
    from marine_formation import dynamics
    from marine_formation.cli import warmup
    from marine_formation.scenarios import scenario_names

    warmup()
    from marine_formation.reproduce import COMPARED, run_scenario
    from marine_formation.scenarios import paper_eso_test, paper_formation_test

    from marine_formation.metrics import formation_metrics

    for scenario, controllers in ((paper_eso_test(), ("eso_dsc",)), (paper_formation_test(), COMPARED)):
        for name in controllers:  # recorded and scored, as `marine-formation reproduce` runs them
            r = run_scenario(dataclasses.replace(scenario, duration=1.0), name)
            formation_metrics(r.t, r.eta, r.eta_ref, r.tau, r.tau_max, settle_after=0.5)
    for env_id in mf.ENV_IDS:
        env = gym.make(env_id)
        env.reset(seed=0)
        env.step(env.action_space.sample())
    for scenario in scenario_names():
        for options in ({}, {"action_mode": "residual"}):
            env = mf.parallel_env(scenario=scenario, **options)
            env.reset(seed=0)
            env.step({a: np.zeros(3, dtype=np.float32) for a in env.agents})
    for mode in ("force", "residual"):
        venv = mf.MarineFormationVectorEnv(2, action_mode=mode)
        venv.reset(seed=0)
        venv.step(np.zeros(venv.action_space.shape, dtype=np.float32))
    aec = mf.env()
    aec.reset(seed=0)
    for _ in aec.agent_iter(3):
        aec.step(np.zeros(3, dtype=np.float32))
    eta, nu, tau = np.zeros((2, 3)), np.ones((2, 3)), np.zeros((2, 3))
    model = mf.params.get_vessel_model("fss_supply")
    dynamics.nu_dot(eta, nu, tau, model)
    dynamics.rk4_step(eta, nu, tau, model, 0.1)
    dynamics.coriolis_matrix(nu, model)
    dynamics.damping_matrix(nu, model)
    from marine_formation import hazards

    hazards.cpa_tcpa(100.0, 0.0, -1.0, 0.0)
    hazards.in_domain(100.0, 0.0, 0.0, 76.2)


def _sha256(path: Path) -> str:
    return sha256(path.read_bytes())


def _cache_folders() -> dict[str, str]:
    """numba's per-folder cache subpath (``<folder>_<sha1 of its path>``) of each package folder -> that folder
    relative to the package."""
    folders = {p.parent for p in PACKAGE.rglob("*.py")}
    return {_CacheLocator.get_suitable_cache_subpath(str(f / "x.py")): f.relative_to(PACKAGE).as_posix()
            for f in folders}


def compile_into(cache: Path) -> float:
    """Run :func:`exercise` in a new process that compiles into ``cache``; its wall time [s]."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), MARINE_FORMATION_KERNELS="generic")
    env.pop("NUMBA_CPU_NAME", None)
    env.pop("NUMBA_CPU_FEATURES", None)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "from marine_formation.precompile import exercise; exercise()"],
                   env=env, check=True, cwd=tempfile.gettempdir())
    return time.perf_counter() - start


def write(cache: Path, out: Path) -> dict:
    """Copy the cache files of ``cache`` into ``out`` under the package's layout, with ``manifest.json``."""
    import llvmlite.binding as ll
    import numba

    subpaths = _cache_folders()
    tmp = Path(tempfile.mkdtemp(prefix=".kernels-", dir=out.parent))
    files = {}
    for sub in sorted(cache.iterdir()):
        rel = subpaths.get(sub.name)
        if rel is None:  # a kernel of another package
            continue
        for f in sorted(sub.iterdir()):
            if f.suffix in (".nbi", ".nbc"):
                name = (Path(rel) / f.name).as_posix()
                (tmp / rel).mkdir(parents=True, exist_ok=True)
                shutil.copyfile(f, tmp / name)
                files[name] = _sha256(f)
    manifest = {"format": 1, "numba": numba.__version__, "python": list(sys.version_info[:2]),
                "triple": ll.get_process_triple(), "cpu": "generic", "sources": package_sources(), "files": files}
    (tmp / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    if out.exists():
        shutil.rmtree(out)
    tmp.rename(out)
    return manifest


def _numba_version() -> str:
    import numba

    return numba.__version__


def reusable(folder: Path) -> bool:
    """Whether ``folder`` holds shipped kernels of this numba and of these very sources, every file intact."""
    import numba

    try:
        manifest = json.loads((folder / "manifest.json").read_text())
        return (manifest.get("numba") == numba.__version__ and manifest.get("sources") == package_sources()
                and manifest.get("python") == list(sys.version_info[:2])
                and all(_sha256(folder / name) == digest for name, digest in manifest["files"].items()))
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return False


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m marine_formation.precompile", description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=PACKAGE / "_kernels", help="the folder to write (replaced)")
    parser.add_argument("--reuse", type=Path, default=None,
                        help="copy this folder instead of compiling, where it was built for this numba and these sources")
    parser.add_argument("--force", action="store_true", help="compile even where --out is up to date")
    args = parser.parse_args(argv)
    out = args.out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    if not args.force and reusable(out):
        print(f"kernels in {out} are up to date (numba {_numba_version()}, these sources)")
        return 0
    if args.reuse is not None and args.reuse.resolve() != out and reusable(args.reuse):
        if out.exists():
            shutil.rmtree(out)
        shutil.copytree(args.reuse, out)
        print(f"kernels copied from {args.reuse} to {out}")
        return 0
    with tempfile.TemporaryDirectory(prefix="marine_formation-precompile-") as cache:
        seconds = compile_into(Path(cache))
        manifest = write(Path(cache), out)
    size = sum((out / name).stat().st_size for name in manifest["files"]) / 1e6
    print(f"{len(manifest['files'])} kernel files ({size:.1f} MB) compiled in {seconds:.0f} s into {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
