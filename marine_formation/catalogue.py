"""What the package offers, written from its registries: the env ids with their agents and spaces, the scenario
suite and the controllers. The README and the docs hold these lists between ``<!-- catalogue:NAME -->`` markers;
``tests/test_readme.py`` keeps them equal (``python -m marine_formation.catalogue`` prints them all)."""

from __future__ import annotations

from .defaults import ENV_ID, RESIDUAL_ENV_ID, TRACKING_ENV_ID

WHAT = {
    ENV_ID: "the fleet as one agent (centralised), thrust commands",
    RESIDUAL_ENV_ID: "the fleet as one agent, corrections on top of the expert (`a = 0` is the expert)",
    TRACKING_ENV_ID: "one vessel tracking the path",
}


def envs() -> str:
    """The Gymnasium ids and the PettingZoo entry points: agents, observation and action spaces (defaults)."""
    import gymnasium as gym

    from . import ENV_IDS, parallel_env

    rows = ["| entry point | agents | observation | action | what |", "|---|---|---|---|---|"]
    for env_id in ENV_IDS:
        env = gym.make(env_id)
        rows.append(f"| `gymnasium.make(\"{env_id}\")` | 1 | `Box{env.observation_space.shape}` | "
                    f"`Box(-1, 1, {env.action_space.shape})` | {WHAT[env_id]} |")
        env.close()
    par = parallel_env()
    agents = par.possible_agents
    rows.append(f"| `marine_formation.parallel_env()` (PettingZoo parallel), `marine_formation.env()` (AEC) | "
                f"`{agents[0]}` ... `{agents[-1]}` | `Box{par.observation_space(agents[0]).shape}` each | "
                f"`Box(-1, 1, {par.action_space(agents[0]).shape})` each | one agent per vessel; `state()` for a "
                "centralised critic |")
    rows.append("| `gymnasium.make_vec(ID, num_envs=N)`, `marine_formation.envs.sb3.SharedPolicyVecEnv(n_fleets=N)` | "
                "N fleets | batched | batched | the native vector env; one SB3 env per vessel |")
    return "\n".join(rows)


def scenarios() -> str:
    """The suite, one line each: ``name`` (version): what it is; the hazard scenarios on one line."""
    from .scenarios import SUITE

    lines = [f"- `{s.name}` (v{s.version}): {s.summary}" for s in SUITE.values() if s.group == "formation"]
    hazards = [s for s in SUITE.values() if s.group == "hazards"]
    versions = sorted({s.version for s in hazards})
    names = ", ".join(f"`{s.name}`" if len(versions) == 1 else f"`{s.name}` (v{s.version})" for s in hazards)
    version = f" (v{versions[0]})" if len(versions) == 1 else ""
    return "\n".join(lines + [f"- obstacles and traffic{version}, [docs/hazards.md](docs/hazards.md): {names}"])


def controllers() -> str:
    """The built-in controllers, one line each (the registry's, then the MPC)."""
    from .control import CONTROLLERS

    lines = [f"- `{name}`: {entry.summary}" for name, entry in CONTROLLERS.items()]
    return "\n".join(lines + ["- `mpc`: nonlinear MPC on CasADi + IPOPT that knows the thrusters' limits, rate and "
                              "lag (the `mpc` extra; acts from outside the loop)"])


def families() -> str:
    """The shipped policy families, one line each (:mod:`marine_formation.zoo`)."""
    from . import zoo

    def trained_on(scenario: str) -> str:
        n = scenario.count(",") + 1
        return f"`{scenario}`" if n == 1 else f"a mixture of {n} scenarios"

    return "\n".join(f"- `{f.name}`: {f.algorithm} ({f.library}), {f.mode}, on {trained_on(f.scenario)}"
                     for f in zoo.families().values())


SECTIONS = {"envs": envs, "scenarios": scenarios, "controllers": controllers, "families": families}


def block(name: str) -> str:
    """Section ``name`` between its markers, as the README holds it."""
    return f"<!-- catalogue:{name} -->\n{SECTIONS[name]()}\n<!-- /catalogue:{name} -->"


if __name__ == "__main__":
    for name in SECTIONS:
        print(block(name), end="\n\n")
