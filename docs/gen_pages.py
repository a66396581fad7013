"""Pages generated from the code at every docs build (mkdocs-gen-files): nothing here is written by hand.

- ``envs/``: one page per registered env id, from the env classes' docstrings (the tables stay in the
  code), with its ``gym.make`` options, spaces and a frame rendered from the env after a minute of the
  expert;
- ``reproduction-figures.md``: the figures and metrics of ``marine-formation reproduce``, run now;
- ``notebooks/``: the notebooks with their committed outputs (``make notebooks`` executes them);
- ``reference/``: the API reference, one page per public module (mkdocstrings).
"""

from __future__ import annotations

import io
import re
import tempfile
from pathlib import Path

import gymnasium as gym
import mkdocs_gen_files
import numpy as np

import marine_formation

ROOT = Path(__file__).resolve().parents[1]

# every module but the private ones (_*.py), in reading order; tests/test_docs.py checks none is missing
PUBLIC_MODULES = [
    "marine_formation", "marine_formation.defaults", "marine_formation.envs", "marine_formation.envs.config", "marine_formation.envs.parallel",
    "marine_formation.envs.gym_env", "marine_formation.envs.vector", "marine_formation.envs.sb3",
    "marine_formation.envs.wrappers", "marine_formation.envs.task", "marine_formation.envs.mixture", "marine_formation.envs.outputs",
    "marine_formation.envs.rendering", "marine_formation.envs.batched_torchrl", "marine_formation.scenarios", "marine_formation.params",
    "marine_formation.trajectories", "marine_formation.dynamics", "marine_formation.disturbances",
    "marine_formation.actuators", "marine_formation.sensors", "marine_formation.safety", "marine_formation.hazards",
    "marine_formation.hazards.spec", "marine_formation.hazards.geometry", "marine_formation.hazards.traffic",
    "marine_formation.hazards.outputs", "marine_formation.hazards.world",
    "marine_formation.closed_loop", "marine_formation.sim", "marine_formation.frames", "marine_formation.noise",
    "marine_formation.control", "marine_formation.control.base", "marine_formation.control.eso_dsc",
    "marine_formation.control.gains", "marine_formation.control.fal", "marine_formation.control.pd",
    "marine_formation.control.stage", "marine_formation.control.mpc", "marine_formation.metrics",
    "marine_formation.runner", "marine_formation.reproduce", "marine_formation.benchmark",
    "marine_formation.benchmark.run", "marine_formation.benchmark.report",
    "marine_formation.benchmark.aggregate", "marine_formation.benchmark.series", "marine_formation.benchmark.figures",
    "marine_formation.benchmark.html", "marine_formation.benchmark.schema", "marine_formation.benchmark.escape",
    "marine_formation.policies", "marine_formation.policies.specs", "marine_formation.policies.formats",
    "marine_formation.policies.sb3", "marine_formation.policies.shaping",
    "marine_formation.datasets", "marine_formation.imitation", "marine_formation.integrations",
    "marine_formation.rllib_modules", "marine_formation.plotting", "marine_formation.throughput", "marine_formation.precompile", "marine_formation.cli", "marine_formation.extras",
    "marine_formation.evaluation", "marine_formation.catalogue", "marine_formation.zoo",
]


def _png(image: np.ndarray) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    plt.imsave(buffer, image, format="png")
    return buffer.getvalue()


def _docstrings(*paths: str) -> list[str]:
    """The docstrings of ``paths`` as the API reference renders them: through griffe with the roles extension,
    so their cross-references resolve (or fail the strict build) the same way."""
    import griffe

    pkg = griffe.load("marine_formation", search_paths=[str(ROOT)],
                      extensions=griffe.load_extensions(str(ROOT / "docs" / "griffe_roles.py") + ":SphinxRoles"))
    return [pkg[path.removeprefix("marine_formation.")].docstring.value for path in paths]


def _demoted(doc: str, levels: int = 1) -> str:
    """Markdown headings one level down (the page's own title is the only h1)."""
    return re.sub(r"^(#+) ", lambda m: "#" * (len(m.group(1)) + levels) + " ", doc, flags=re.M)


def env_pages() -> None:
    summary = []
    gym_doc, parallel_doc = _docstrings("marine_formation.envs.gym_env.MarineFormationEnv",
                                        "marine_formation.envs.parallel.MarineFormationParallelEnv")
    for env_id, kwargs in marine_formation.ENV_IDS.items():
        # the picture: the same env with the expert as the residual base and the zero action
        env = gym.make(env_id, render_mode="rgb_array", action_mode="residual")
        env.reset(seed=0)
        for _ in range(120):  # a minute at the default decision step
            env.step(np.zeros(env.action_space.shape, np.float32))
        frame = env.render()
        cfg = env.unwrapped.config.resolved
        spaces = gym.make(env_id)
        slug = env_id.lower()
        with mkdocs_gen_files.open(f"envs/{slug}.png", "wb") as f:
            f.write(_png(frame))
        page = [
            f"# {env_id}", "",
            f"![{env_id} after 60 s of the expert, seed 0]({slug}.png)", "",
            "*After 60 s of the expert (ESO + DSC as the residual base, zero action), seed 0: hulls to scale, "
            "and the leader's path.*", "",
            "| property | value |", "|---|---|",
            f"| make | `gymnasium.make(\"{env_id}\")` |",
            f"| options | `{kwargs}` over the defaults (any argument below can be passed to `make`) |",
            f"| PettingZoo | `marine_formation.parallel_env(**{kwargs})` |",
            f"| action space | `{spaces.action_space}` |",
            f"| observation space | `{spaces.observation_space}` |",
            f"| episode | {spaces.spec.max_episode_steps} decision steps of {cfg.decision_dt} s |", "",
            "## The centralised view", "",
            _demoted(gym_doc, 1), "",
            "## The per-vessel task (the parallel env's documentation)", "",
            _demoted(parallel_doc, 1), "",
            "API: [`MarineFormationEnv`][marine_formation.envs.gym_env.MarineFormationEnv], "
            "[`MarineFormationParallelEnv`][marine_formation.envs.parallel.MarineFormationParallelEnv], "
            "[`FormationConfig`][marine_formation.envs.config.FormationConfig].", "",
        ]
        with mkdocs_gen_files.open(f"envs/{slug}.md", "w") as f:
            f.write("\n".join(page))
        summary.append(f"* [{env_id}]({slug}.md)")
        env.close()
        spaces.close()
    with mkdocs_gen_files.open("envs/SUMMARY.md", "w") as f:
        f.write("\n".join(summary) + "\n")


def reproduction_page() -> None:
    from marine_formation.reproduce import reproduce

    with tempfile.TemporaryDirectory() as tmp:
        result = reproduce(tmp, progress=False)
        lines = ["# Reproduction figures", "",
                 "Made by `marine-formation reproduce` (the paper's section 4 with the default gains) during this "
                 f"build, in {result['seconds']:.0f} s. What each figure shows, and the departures from the "
                 "paper, are in [Reproduction](reproduction.md).", "", "## Metrics", "",
                 _demoted(Path(tmp, "metrics.md").read_text(), 2), "", "## Figures", ""]
        for figure in sorted(Path(p) for p in result["figures"]):
            if figure.suffix != ".png":
                continue
            with mkdocs_gen_files.open(f"figures/{figure.name}", "wb") as f:
                f.write(figure.read_bytes())
            lines += [f"### {figure.stem}", "", f"![{figure.stem}](figures/{figure.name})", ""]
    with mkdocs_gen_files.open("reproduction-figures.md", "w") as f:
        f.write("\n".join(lines))


def notebook_pages() -> None:
    summary = []
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        with mkdocs_gen_files.open(f"notebooks/{path.name}", "wb") as f:
            f.write(path.read_bytes())
        summary.append(f"* [{path.stem.replace('_', ' ')}]({path.name})")
    with mkdocs_gen_files.open("notebooks/SUMMARY.md", "w") as f:
        f.write("\n".join(summary) + "\n")


def reference_pages() -> None:
    summary = []
    for module in PUBLIC_MODULES:
        page = module.replace(".", "/") + ".md"
        with mkdocs_gen_files.open(f"reference/{page}", "w") as f:
            f.write(f"# `{module}`\n\n::: {module}\n")
        depth = module.count(".")
        summary.append("    " * max(depth - 1, 0) + f"* [{module}]({page})")
    with mkdocs_gen_files.open("reference/SUMMARY.md", "w") as f:
        f.write("\n".join(summary) + "\n")


env_pages()
reproduction_page()
notebook_pages()
reference_pages()
