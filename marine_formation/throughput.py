"""Throughput benchmarks (``marine-formation bench``): numbers printed, never asserted.

Sections: compile cost of the kernels; bare dynamics; the PettingZoo parallel
env beside PettingZoo MPE ``simple_spread`` (3 agents, continuous actions) in
the same run; the batched vector env; the paper's formation scenario with the
expert in the loop, as a real-time factor.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np

from .defaults import ENV_ID, RESIDUAL_ENV_ID


def _rate(fn, min_seconds: float) -> float:
    """Calls of ``fn`` per second, timed for at least ``min_seconds`` after one warm-up call."""
    fn()
    n, start = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        elapsed = time.perf_counter() - start
        if elapsed >= min_seconds:
            return n / elapsed


#: What a new user builds first, in this order, each as ``make + reset + first step`` (a view of a kernel
#: already compiled costs nothing: the vector env and the Gymnasium env share the parallel env's).
COLD_VARIANTS = {
    f"force (gym.make {ENV_ID})": f"e = gym.make('{ENV_ID}'); e.reset(seed=0); "
                                           "e.step(e.action_space.sample())",
    "residual over eso_dsc (parallel env)": "e = mf.parallel_env(action_mode='residual'); e.reset(seed=0); "
                                            "e.step({a: np.zeros(3) for a in e.agents})",
    "residual over pd": "e = mf.parallel_env(action_mode='residual', base_controller='pd'); e.reset(seed=0); "
                        "e.step({a: np.zeros(3) for a in e.agents})",
    "residual over dsc_no_eso": "e = mf.parallel_env(action_mode='residual', base_controller='dsc_no_eso'); "
                                "e.reset(seed=0); e.step({a: np.zeros(3) for a in e.agents})",
    "vector env, 64 envs, residual": "v = mf.MarineFormationVectorEnv(64, action_mode='residual'); v.reset(seed=0); "
                                     "v.step(np.zeros(v.action_space.shape, dtype=np.float32))",
    "the paper's scenario (runner, 10 s)": "from marine_formation.reproduce import run_scenario; "
                                           "from marine_formation.scenarios import paper_formation_test; "
                                           "import dataclasses; run_scenario(dataclasses.replace("
                                           "paper_formation_test(), duration=10.0), record=False)",
}


#: The processes of :func:`compile_cost`, in order: ``(label, MARINE_FORMATION_KERNELS, a new empty cache)``.
START_CASES = (("shipped", "shipped", True), ("compiled", "generic", True), ("cached", "generic", False))


def compile_cost() -> dict[str, dict[str, float]]:
    """Seconds of each of :data:`COLD_VARIANTS` (the import first) in new processes with no numba cache of the
    user's: ``shipped``, a fresh install's (the package's shipped kernels, ``marine_formation/_shipped.py``);
    ``compiled``, nothing shipped (every kernel compiled); ``cached``, a process that finds what ``compiled``
    cached."""
    lines = ["import time, json; t = time.perf_counter()",
             "import numpy as np, gymnasium as gym, marine_formation as mf", "out = {'import': time.perf_counter() - t}"]
    for name, code in COLD_VARIANTS.items():
        lines += ["t = time.perf_counter()", code, f"out[{name!r}] = time.perf_counter() - t"]
    lines.append("print(json.dumps(out))")
    out = {}
    with tempfile.TemporaryDirectory() as root:
        for k, (label, kernels, fresh) in enumerate(START_CASES):
            cache = os.path.join(root, str(k if fresh else k - 1))
            env = {key: v for key, v in os.environ.items() if key not in ("NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES")}
            env.update(NUMBA_CACHE_DIR=cache, MARINE_FORMATION_KERNELS=kernels)
            res = subprocess.run([sys.executable, "-c", "\n".join(lines)], capture_output=True, text=True, env=env,
                                 check=True, cwd=root)
            out[label] = json.loads(res.stdout.strip().splitlines()[-1])
    return out


def mpe_module(package: str = "mpe2"):
    """``(module, name)`` of the newest ``simple_spread`` that MPE2 ships (``simple_spread_v4`` in MPE2 1.2), or
    ``(None, reason)``."""
    try:
        root = importlib.import_module(package)
    except ImportError:
        return None, f"n/a (pip install {package}, or marine_formation[bench])"
    import pkgutil

    versions = [m.name for m in pkgutil.iter_modules(root.__path__) if re.fullmatch(r"simple_spread_v\d+", m.name)]
    if not versions:
        return None, f"n/a ({package} {_version(package)} has no simple_spread)"
    name = max(versions, key=lambda n: int(n.rsplit("_v", 1)[1]))
    return importlib.import_module(f"{package}.{name}"), f"{package} {_version(package)} {name}"


def _version(dist: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(dist)
    except PackageNotFoundError:
        return "?"


def bare_dynamics(min_seconds: float) -> list[tuple[str, float, float]]:
    """(shape, batch-steps/s, vessel-steps/s) of ``Simulator.step`` with one RK4 substep per call,
    and of the kernel alone with 100 substeps per call."""
    from .sim import Simulator

    rows = []
    for E, V in ((1, 3), (64, 3), (1024, 3), (1, 50)):
        sim = Simulator(n_envs=E, n_vessels=V, dt=0.1, disturbance="paper")
        sim.reset(rngs=[np.random.default_rng(i) for i in range(E)])
        tau = np.zeros((E * V, 3))
        per_call = _rate(lambda: sim.step_unchecked(tau, 1), min_seconds)
        substeps = 100
        many = _rate(lambda: sim.step_unchecked(tau, substeps), min_seconds) * substeps
        rows.append((f"({E}, {V})", per_call, per_call * E * V, many, many * E * V))
    return rows


def parallel_env_rate(min_seconds: float, **config) -> float:
    from . import parallel_env

    env = parallel_env(**config)
    env.reset(seed=0)
    actions = {a: np.zeros(3, dtype=np.float32) for a in env.possible_agents}

    def step():
        if not env.agents:
            env.reset()
        env.step(actions)

    return _rate(step, min_seconds)


def gym_env_rate(min_seconds: float, env_id: str) -> float:
    """Steps/s of ``gymnasium.make(env_id)`` with its default wrappers (order enforcing, the passive env checker,
    the time limit), restarted when an episode ends."""
    import gymnasium as gym

    env = gym.make(env_id)
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, dtype=np.float32)

    def step():
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

    return _rate(step, min_seconds)


def step_breakdown(min_seconds: float, **config) -> dict[str, float]:
    """Microseconds per step: the PettingZoo view, the batched core (``FormationTask.step``
    with observations, rewards and episode ends), and the compiled decision step alone
    (physics, loads, guard). Episodes are restarted every 1000 steps."""
    from . import parallel_env

    env = parallel_env(max_episode_steps=1000, **config)
    env.reset(seed=0)
    task = env.task
    actions = {a: np.zeros(3, dtype=np.float32) for a in env.possible_agents}
    a = np.zeros((1, env.config.n_vessels, 3))

    def restarting(step):
        def run():
            if task.steps[0] >= 1000 or task.terminated[0]:
                env.reset()
            step()
        return run

    loop, n_ctrl = task.loop, env.config.resolved.n_control_per_decision
    flat = a.reshape(-1, 3)

    def decision_only():
        loop.actions[:] = flat
        loop.step(n_ctrl)
        task.steps += 1

    return {
        "parallel env step": 1e6 / _rate(restarting(lambda: env.step(actions)), min_seconds),
        "FormationTask.step": 1e6 / _rate(restarting(lambda: task.step(a)), min_seconds),
        "closed loop (compiled)": 1e6 / _rate(restarting(decision_only), min_seconds),
    }


def mpe_rate(min_seconds: float) -> tuple[float | None, str]:
    """Steps/s of the newest MPE2 ``simple_spread`` (3 agents, continuous actions) and its name."""
    module, name = mpe_module()
    if module is None:
        return None, name
    env = module.parallel_env(N=3, continuous_actions=True, max_cycles=10**9)
    env.reset(seed=0)
    actions = {a: env.action_space(a).sample() for a in env.agents}
    return _rate(lambda: env.step(actions), min_seconds), name


def vector_rate(min_seconds: float, num_envs: int, **config) -> float:
    from .envs.vector import MarineFormationVectorEnv

    venv = MarineFormationVectorEnv(num_envs, **config)
    venv.reset(seed=0)
    a = np.zeros(venv.action_space.shape, dtype=np.float32)
    return _rate(lambda: venv.step(a), min_seconds)


def hazard_bench_spec():
    """The bench's world of 8 hazards: 4 buoys along the path 400 m to starboard and 4 crossing ships passing
    300-500 m off the formation's centre (clear of it, so no episode ends in the measurement)."""
    from .hazards import Encounter, HazardSpec, Obstacle

    buoys = tuple(Obstacle.circle(0.0, 400.0, 20.0, at=float(t)) for t in (100, 200, 300, 400))
    ships = tuple(Encounter(kind, time=(100.0, 500.0), cpa=(300.0, 500.0))
                  for kind in ("crossing_give_way", "crossing_stand_on") * 2)
    return HazardSpec(obstacles=buoys, encounters=ships)


def paper_real_time_factor() -> tuple[float, float]:
    from .reproduce import run_scenario
    from .scenarios import paper_formation_test

    s = paper_formation_test()
    run_scenario(s, record=False)  # warm-up
    start = time.perf_counter()
    run_scenario(s, record=False)
    wall = time.perf_counter() - start
    return s.duration / wall, wall


def run_all(quick: bool = False, peers: bool = True) -> dict:
    t = 0.3 if quick else 1.5
    results: dict = {}
    print("marine_formation benchmark (1 process; 1 thread except the large vector batches; numbers vary with the "
          "machine)\n")
    cc = compile_cost()
    results["compile"] = cc
    print("Start-up: new processes with no numba cache of the user's build, reset and step each variant in turn, "
          "the import first: with the kernels a wheel ships (a fresh install), with none shipped (every kernel "
          "compiled here), and a process that finds what the second one cached")
    print(f"{'variant':>40} | {'shipped [s]':>11} | {'compiled [s]':>12} | {'cached [s]':>10}")
    columns = (("shipped", 11), ("compiled", 12), ("cached", 10))  # the header's widths
    for name in ("import", *COLD_VARIANTS):
        print(f"{name:>40} | " + " | ".join(f"{cc[label][name]:{w}.2f}" for label, w in columns))
    print(f"{'total':>40} | " + " | ".join(f"{sum(cc[label].values()):{w}.2f}" for label, w in columns) + "\n")

    print("Bare dynamics (Simulator.step, RK4 of 0.1 s, eq. 35 load evaluated at every stage)")
    print(f"{'(n_envs, n_vessels)':>20} | {'calls/s, 1 substep':>19} | {'vessel-steps/s':>14} | "
          f"{'substeps/s, 100/call':>21} | {'vessel-steps/s':>14}")
    rows = bare_dynamics(t)
    for shape, a, b, c, d in rows:
        print(f"{shape:>20} | {a:19,.0f} | {b:14,.0f} | {c:21,.0f} | {d:14,.0f}")
    results["dynamics"] = rows

    print("\nPettingZoo parallel env, 3 vessels, default config; one step = one decision step of 0.5 s = 5 RK4 "
          "substeps of 0.1 s (residual: the ESO+DSC expert runs in the loop at 0.1 s, 5 controller steps)")
    force = parallel_env_rate(t)
    residual = parallel_env_rate(t, action_mode="residual")
    gym_residual = gym_env_rate(t, RESIDUAL_ENV_ID)
    mpe, mpe_name = mpe_rate(t) if peers else (None, "skipped (--skip-peers)")
    results.update(parallel_force=force, parallel_residual=residual, gym_residual=gym_residual, mpe=mpe,
                   mpe_name=mpe_name)
    print(f"{'env':>40} | {'steps/s':>10} | {'x MPE':>6}")
    for name, rate in (("marine_formation force (parallel env)", force),
                       ("marine_formation residual (parallel env)", residual),
                       (f"{RESIDUAL_ENV_ID} (gym.make)", gym_residual), (f"{mpe_name}, continuous", mpe)):
        if rate is None:
            print(f"{name:>40} |")
            continue
        ratio = f"{rate / mpe:6.1f}" if mpe else "   n/a"
        print(f"{name:>40} | {rate:10,.0f} | {ratio}")

    for mode in ("force", "residual"):
        parts = step_breakdown(t, action_mode=mode)
        results[f"breakdown_{mode}"] = parts
        print(f"  {mode:8s} us/step: " + ", ".join(f"{k} {v:.1f}" for k, v in parts.items()))

    from .closed_loop import THREADED_MIN_ENVS, n_threads

    print(f"\nVector env (MarineFormationVectorEnv, force mode, observations and rewards included; batches of "
          f"{THREADED_MIN_ENVS}+ envs on {n_threads()} threads, NUMBA_NUM_THREADS)")
    for n in (64, 1024, 4096):
        rate = vector_rate(t, n)
        results[f"vector_{n}"] = rate
        print(f"{n:5d} envs x 3 vessels: {rate:8,.0f} batch-steps/s = {rate * n * 3:12,.0f} vessel decision-steps/s "
              f"({rate * n * 3 * 5:12,.0f} vessel RK4 substeps/s)")

    spec = hazard_bench_spec()
    print("\nHazards: 8 per env (4 buoys, 4 crossing ships; throughput.hazard_bench_spec), "
          "observe_hazards=4, against the same env without hazards measured here")
    rows = (("parallel env, force", lambda **kw: parallel_env_rate(t, **kw)),
            ("vector env 1024 x 3, force", lambda **kw: vector_rate(t, 1024, **kw)))
    for key, (name, rate_of) in zip(("parallel", "vector"), rows):
        plain, with_hazards = rate_of(), rate_of(hazards=spec, observe_hazards=4)
        results[f"hazards_{key}"] = (plain, with_hazards)
        print(f"{name:>40} | {plain:10,.0f} steps/s without | {with_hazards:10,.0f} with | "
              f"{with_hazards / plain:5.0%} kept")

    from .envs.sb3 import SharedPolicyVecEnv

    makers = {"sb3": ("SB3 SharedPolicyVecEnv (one SB3 env per vessel)", SharedPolicyVecEnv)}
    if importlib.util.find_spec("supersuit") is not None:
        from .integrations import supersuit_vec_env

        makers["supersuit"] = ("SuperSuit + SB3 (integrations.supersuit_vec_env, the same layout)", supersuit_vec_env)
    for key, (title, make) in makers.items():
        print(f"\n{title}, residual mode")
        for fleets in (8, 256):
            venv = make(fleets, action_mode="residual")
            venv.seed(0)
            venv.reset()
            a = np.zeros((venv.num_envs, 3), dtype=np.float32)
            rate = _rate(lambda: venv.step(a), t)
            results[f"{key}_{fleets}"] = rate
            print(f"{fleets:5d} fleets x 3 vessels: {rate:8,.0f} steps/s = {rate * venv.num_envs:12,.0f} vessel-steps/s")

    rtf, wall = paper_real_time_factor()
    results["paper_rtf"] = rtf
    print(f"\nPaper's formation scenario (3 vessels, 2000 s, ESO+DSC at 0.1 s, RK4 at 0.1 s): "
          f"{wall:.2f} s wall = {rtf:,.0f}x real time")
    print_targets(results)
    print("\nMulti-agent libraries (each in its own venv): TorchRL collection through the batched env, "
          "`.venv-torchrl/bin/python experiments/scripts/torchrl_collection.py` (target >= 100,000 vessel-frames/s); RLlib "
          "env-runner sampling, `.venv-rllib/bin/python experiments/scripts/rllib_sampling.py` (target >= 6,250 env steps/s)")
    return results


def print_targets(results: dict) -> None:
    """The project's throughput and start-up targets against this run (docs/architecture.md says why)."""
    shipped = {k: v for k, v in results["compile"]["shipped"].items() if k != "import"}
    first, *rest = shipped.values()
    first += results["compile"]["shipped"]["import"]
    mpe = results.get("mpe")
    vector = results["vector_1024"] * 1024 * 3
    rows = [("fresh install: import to first step <= 5 s", f"{first:.1f} s", first <= 5.0),
            ("fresh install: each further variant <= 3 s", f"at most {max(rest):.1f} s", max(rest) <= 3.0)]
    if mpe:
        rows += [("parallel env, force >= 15x MPE", f"{results['parallel_force'] / mpe:.1f}x",
                  results["parallel_force"] >= 15 * mpe),
                 ("residual env through gym.make >= 10x MPE", f"{results['gym_residual'] / mpe:.1f}x",
                  results["gym_residual"] >= 10 * mpe)]
    for key, name, share in (("parallel", "parallel env keeps >= 70 % with 8 hazards", 0.7),
                             ("vector", "vector env keeps >= 60 % with 8 hazards", 0.6)):
        if f"hazards_{key}" in results:
            plain, with_hazards = results[f"hazards_{key}"]
            rows.append((name, f"{with_hazards / plain:.0%}", with_hazards >= share * plain))
    rows += [("vector env 1024 x 3 >= 2M vessel decision-steps/s", f"{vector / 1e6:.2f}M", vector >= 2e6),
             ("paper's scenario >= 10,000x real time", f"{results['paper_rtf']:,.0f}x", results["paper_rtf"] >= 1e4)]
    print("\nTargets (this run)")
    for name, value, met in rows:
        print(f"{name:>52} | {value:>12} | {'met' if met else 'MISSED'}")
