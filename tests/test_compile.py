"""The compiled core compiles once: copies, pickles, autoresets and every view reuse the specializations already
compiled (counted on numba's dispatchers). That results do not depend on whether a kernel was compiled, loaded
from the on-disk cache or shipped is tests/test_shipped.py's."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

SIGNATURES = textwrap.dedent("""
    import copy, json, pickle, sys
    import numpy as np, gymnasium as gym
    import marine_formation as mf
    from marine_formation._jit import signature_counts
    from marine_formation.envs.sb3 import SharedPolicyVecEnv

    def steps(env, n=2):
        env.reset(seed=0)
        for _ in range(n):
            env.step({a: np.full(3, 0.2, dtype=np.float32) for a in env.agents})

    force, residual = mf.parallel_env(), mf.parallel_env(action_mode="residual")
    steps(force); steps(residual)
    first = signature_counts()
    for env in (force, residual):
        steps(copy.deepcopy(env)); steps(pickle.loads(pickle.dumps(env)))
    steps(mf.parallel_env(expert_labels=True))  # force mode with the controller in shadow
    g = gym.make("MarineFormation-v5"); g.reset(seed=0); g.step(g.action_space.sample())
    g2 = copy.deepcopy(g); g2.step(g2.action_space.sample())
    venv = mf.MarineFormationVectorEnv(4, action_mode="residual", max_episode_steps=2, sensor="rtk",
                                       disturbance="rough")
    venv.reset(seed=0)
    for _ in range(5):  # episodes end at step 2: the next step autoresets them
        venv.step(np.zeros(venv.action_space.shape, dtype=np.float32))
    venv.task.step(np.zeros((4, 3, 3)), active=np.array([1, 3]))  # a subset steps, as an autoreset does
    sb3 = SharedPolicyVecEnv(3, action_mode="residual"); sb3.reset()
    sb3.step(np.zeros((sb3.num_envs, 3), dtype=np.float32))
    aec = mf.env(); aec.reset(seed=0)
    for agent in aec.agent_iter(6):
        aec.step(np.zeros(3, dtype=np.float32))
    # hazards (obstacles, traffic, a noisy hazard sensor, their observation) run the same specializations
    from marine_formation.hazards import HazardSpec
    steps(mf.parallel_env(hazards=HazardSpec(random_encounters=3, sensor="radar"), observe_hazards=2))
    steps(mf.parallel_env(hazards="channel", action_mode="residual"))
    hv = mf.MarineFormationVectorEnv(3, hazards="traffic", observe_hazards=4); hv.reset(seed=0)
    hv.step(np.zeros(hv.action_space.shape, dtype=np.float32))
    json.dump({"first": first, "after": signature_counts()}, sys.stdout)
""")


def test_copies_pickles_autoresets_and_every_view_reuse_the_compiled_signatures():
    out = subprocess.run([sys.executable, "-c", SIGNATURES], capture_output=True, text=True, check=True)
    counts = json.loads(out.stdout)
    # a kernel first called later (the hazards' geometry at a reset) compiles once; none compiles twice
    grown = {k: (counts["first"].get(k, 0), n) for k, n in counts["after"].items()
             if n > (counts["first"].get(k, 0) or 1)}
    assert not grown, f"new specializations compiled: {grown}"
    # one specialization per controller type (force: none; residual: ESO + DSC)
    assert counts["first"]["marine_formation.envs.outputs.task_step"] == 2
    assert max(counts["after"].values()) <= 2, counts["after"]
