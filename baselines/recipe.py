"""A training run as data: :class:`Recipe` holds every option of ``baselines/train.py`` with its default, reads
and writes command-line arguments and TOML, and checks itself. ``train.py`` builds its parser from the fields,
writes ``recipe.toml`` in each run folder, and reruns one with ``--recipe FILE`` (further flags override it);
the ladder's rungs (``baselines/ladder.py``) are recipes.

    from recipe import Recipe
    recipe = Recipe(scenario="hard", timesteps=300_000, out="runs/hard")
    recipe.to_args()            # ['--scenario', 'hard', '--timesteps', '300000', '--out', 'runs/hard']
    Recipe.from_toml(recipe.to_toml()) == recipe
"""

from __future__ import annotations

import argparse
import json
import shlex
from dataclasses import MISSING, asdict, dataclass, field, fields

from marine_formation.control import CONTROLLERS
from marine_formation.defaults import DECISION_DT, EPISODE_SECONDS

ALGOS = ("ppo", "sac", "td3")
SCRIPT = "baselines/train.py"


def option(default, help: str, **argparse_kwargs):
    """A field of the recipe: its default, its help text and what argparse needs beyond its type."""
    make = {"default_factory": default} if callable(default) else {"default": default}
    return field(**make, metadata={"help": help, **argparse_kwargs})


@dataclass
class Recipe:
    """Every option of a training run (the flags of ``baselines/train.py``: ``--NAME-WITH-DASHES``)."""

    algo: str = option("ppo", "the algorithm", choices=ALGOS)
    mode: str = option("residual", "residual (on top of --base) or force (from scratch)", choices=("residual", "force"))
    base: str = option("eso_dsc_robust", "residual mode's base controller (force mode: the level drawn on the curve)")
    scenario: str = option("nominal", "a suite scenario, or a mixture drawn per episode and fleet: 'nominal,hard' or "
                           "'nominal:1,hard:3' (validated on each member)")
    timesteps: int = option(200_000, "vessel-steps of training")
    seed: int = option(0, "the training seed")
    fleets: int | None = option(None, "fleets of the training VecEnv (default 8 for PPO, 2 otherwise)")
    also: list = option(list, "fleets of a scenario of another fleet size trained beside --scenario's (e.g. "
                        "fleet10:1), validated as one more member", nargs="+", metavar="SCENARIO:FLEETS")
    kappa: float = option(0.2, "residual gain")
    decision_dt: float = option(DECISION_DT, "decision step [s]")
    episode_seconds: float = option(EPISODE_SECONDS, "episode length [s]")
    n_steps: int | None = option(None, "PPO: steps per env and rollout (default: up to 512, fewer for a short run)")
    batch_size: int | None = option(None, "PPO: the minibatch in vessel-steps (default up to 256)")
    epochs: int = option(10, "PPO: epochs per rollout")
    log_std_init: float = option(-2.0, "PPO's initial log standard deviation")
    gamma: float | None = option(None, "discount per decision step (default 0.99: a 50 s horizon at the default "
                                 "decision step; the vessel's slowest time constants are minutes)")
    horizon: float | None = option(None, "the discount as a horizon in simulated seconds, gamma = 1 - decision_dt / "
                                   "horizon (instead of --gamma; the same horizon at any decision step)")
    norm_reward: bool = option(True, "scale rewards by the running std of the discounted return (SB3's VecNormalize; "
                               "on by default)", action=argparse.BooleanOptionalAction)
    norm_obs: bool = option(False, "standardise observations by running statistics (VecNormalize), saved in the "
                            "model's .json and applied by the benchmark", action=argparse.BooleanOptionalAction)
    target_kl: float | None = option(None, "PPO: stop an update's epochs once the KL to the rollout's policy passes "
                                     "1.5 x this (from scratch: 0.02; without it PPO's late updates collapsed)")
    learning_rate: float = option(3e-4, "the optimiser's learning rate (the start of a linear schedule)")
    lr_schedule: str = option("constant", "the learning rate constant, or annealed linearly to 0",
                              choices=("constant", "linear"))
    learning_starts: int = option(10_000, "SAC/TD3: vessel-steps of random actions before the first update")
    observe_estimates: bool = option(False, "observe the base ESO's estimates", action="store_true")
    env_options: dict = option(dict, "more env options as a JSON object, e.g. '{\"reward_weights\": {\"effort\": "
                               "20}}' (saved with the model, so the benchmark rebuilds them)", type=json.loads)
    start_average: int = option(0, "PPO residual: start the policy's mean at the average of the base's last K sway "
                                "and yaw commands (needs observe_base_history >= K - 1 in --env-options; "
                                "baselines/start_fit.py) instead of zero", metavar="K")
    start_average_on: list | None = option(None, "--start-average's target only on these scenarios of the mixture "
                                           "(zero, the base's command, on the others): the start has to tell them "
                                           "apart from its observation", type=lambda t: t.split(","), metavar="A,B")
    start_average_balance: float = option(0.0, "weight each scenario's steps in the --start-average-on fit by "
                                          "(P_on / P_s) ** B, P the power of the average's correction (0: plain "
                                          "least squares; 0.5: a share applied where the correction is small costs "
                                          "more)", metavar="B")
    policy_width: int = option(64, "PPO: units in each of the actor's two hidden layers (the critic keeps 64)")
    start_average_steps: int = option(600, "decision steps of the base alone the --start-average fit sees")
    critic_warmup: int = option(0, "PPO: update only the critic for the first STEPS timesteps (the policy as it "
                                "starts: a residual's base, or --start-average's fit), so the first policy updates "
                                "follow a fitted value", metavar="STEPS")
    eval_every: int = option(20_000, "timesteps between validations")
    eval_seeds: int = option(5, "validation seeds (9000 + k)")
    threads: int = option(1, "torch's intra-op threads (default 1: one run per core)")
    out: str = option("runs/train", "the run folder")
    quiet: bool = option(False, "no progress bar, no summary", action="store_true")

    def __post_init__(self):
        self.check()

    # ----------------------------------------------------------------------------- derived values
    @property
    def discount(self) -> float:
        """gamma per decision step: ``--gamma``, or ``1 - decision_dt / --horizon``, or 0.99."""
        if self.horizon is not None:
            return 1.0 - self.decision_dt / self.horizon
        return 0.99 if self.gamma is None else self.gamma

    def also_fleets(self) -> list[tuple[str, int]]:
        """``also`` as ``(scenario, fleets)`` pairs."""
        return [also_fleets(text) for text in self.also]

    def command(self) -> str:
        """The command line that runs this recipe."""
        return f"python {SCRIPT} " + shlex.join(self.to_args())

    # ----------------------------------------------------------------------------------- checks
    def check(self) -> None:
        """Every rule of the options, as a ``ValueError`` naming the flag."""
        if self.algo not in ALGOS or self.mode not in ("residual", "force"):
            raise ValueError(f"--algo must be one of {list(ALGOS)} and --mode residual or force, got {self.algo!r}, "
                             f"{self.mode!r}")
        if self.base not in CONTROLLERS:
            raise ValueError(f"--base must be one of {list(CONTROLLERS)}, got {self.base!r}")
        for text in self.also:
            also_fleets(text)
        owned = {"scenario", "action_mode", "decision_dt", "base_controller", "residual_gain",
                 "observe_base_estimates"}
        if not isinstance(self.env_options, dict) or owned & set(self.env_options):
            raise ValueError(f"--env-options must be a JSON object without the options set by other flags "
                             f"({sorted(owned)}), got {self.env_options!r}")
        if self.start_average and (self.algo != "ppo" or self.mode != "residual" or self.norm_obs or
                                   self.env_options.get("observe_base_history", 0) < self.start_average - 1):
            raise ValueError(f"--start-average {self.start_average} needs --algo ppo, --mode residual, no --norm-obs "
                             f"and observe_base_history >= {self.start_average - 1} in --env-options, got --algo "
                             f"{self.algo}, --mode {self.mode}, --env-options {json.dumps(self.env_options)}")
        if self.start_average_on is not None:
            from marine_formation.scenarios import ScenarioMixture

            try:
                mixture = ScenarioMixture.parse(self.scenario)
            except ValueError:
                mixture = None  # train() reports a bad --scenario itself
            played = [*(mixture.names if mixture else [self.scenario]), *(name for name, _ in self.also_fleets())]
            unknown = [name for name in self.start_average_on if name not in played]
            if not self.start_average or unknown:
                raise ValueError(f"--start-average-on needs --start-average and names among the scenarios trained on "
                                 f"({played}), got {','.join(self.start_average_on)}")
        if self.policy_width != 64 and self.algo != "ppo" or not 1 <= self.policy_width <= 4096:
            raise ValueError(f"--policy-width must be 1-4096 and needs --algo ppo, got {self.policy_width} with "
                             f"--algo {self.algo}")
        if not (0 <= self.start_average_balance <= 2) or (self.start_average_balance and self.start_average_on is None):
            raise ValueError(f"--start-average-balance must be in [0, 2] and needs --start-average-on, got "
                             f"{self.start_average_balance}")
        if not (0 < self.learning_rate <= 1):
            raise ValueError(f"--learning-rate must be in (0, 1], got {self.learning_rate}")
        if self.critic_warmup and (self.algo != "ppo" or not 0 < self.critic_warmup < max(self.timesteps, 1)):
            raise ValueError(f"--critic-warmup needs --algo ppo and fewer steps than --timesteps ({self.timesteps}), "
                             f"got {self.critic_warmup} with --algo {self.algo}")
        if self.gamma is not None and self.horizon is not None:
            raise ValueError("give --gamma or --horizon, not both")
        if self.horizon is not None and not self.horizon > self.decision_dt:
            raise ValueError(f"--horizon must be more than --decision-dt ({self.decision_dt} s), got {self.horizon}")
        if not 0.0 < self.discount <= 1.0:
            raise ValueError(f"--gamma must be in (0, 1], got {self.gamma}")
        if self.target_kl is not None and not self.target_kl > 0:
            raise ValueError(f"--target-kl must be > 0, got {self.target_kl}")
        if self.learning_starts < 0:
            raise ValueError(f"--learning-starts must be >= 0, got {self.learning_starts}")
        for name in ("n_steps", "batch_size", "epochs"):
            if getattr(self, name) is not None and getattr(self, name) < 1:
                raise ValueError(f"--{name.replace('_', '-')} must be >= 1, got {getattr(self, name)}")

    # ------------------------------------------------------------------------- CLI and TOML forms
    @classmethod
    def parser(cls) -> argparse.ArgumentParser:
        """``train.py``'s parser, one flag per field (and ``--recipe FILE``)."""
        p = argparse.ArgumentParser(prog=SCRIPT, description="Train a residual or from-scratch policy (one flag "
                                    "per field of baselines/recipe.py's Recipe).")
        p.add_argument("--recipe", default=None, metavar="FILE", help="start from this recipe (a run folder's "
                       "recipe.toml); the flags given beside it override its values")
        for f in fields(cls):
            kwargs = {k: v for k, v in f.metadata.items()}
            kwargs.setdefault("type", _type(f))
            if kwargs.get("action") is not None:
                kwargs.pop("type")
            p.add_argument("--" + f.name.replace("_", "-"), dest=f.name, default=_default(f), **kwargs)
        return p

    @classmethod
    def from_args(cls, argv=None) -> "Recipe":
        """The recipe of a command line (``--recipe FILE`` first, then the flags); a bad value is a usage error
        naming the flag."""
        p = cls.parser()
        known, _ = p.parse_known_args(argv)
        if known.recipe:
            p.set_defaults(**asdict(cls.from_toml(open(known.recipe).read())))
        args = vars(p.parse_args(argv))
        args.pop("recipe")
        try:
            return cls(**args)
        except ValueError as exc:
            p.error(str(exc))

    def to_args(self) -> list[str]:
        """The flags that give this recipe (the options that differ from their defaults)."""
        out = []
        for f in fields(self):
            value, default = getattr(self, f.name), _default(f)
            if value == default:
                continue
            flag = "--" + f.name.replace("_", "-")
            action = f.metadata.get("action")
            if action == "store_true":
                out.append(flag)
            elif action is argparse.BooleanOptionalAction:
                out.append(flag if value else "--no-" + f.name.replace("_", "-"))
            elif f.name == "env_options":
                out += [flag, json.dumps(value)]
            elif f.name == "start_average_on":
                out += [flag, ",".join(value)]
            elif f.name == "also":
                out += [flag, *value]
            else:
                out += [flag, _text(value)]
        return out

    def to_toml(self) -> str:
        """The recipe as TOML: every field (None ones left out, TOML has no null) and the script it is for."""
        import tomli_w

        body = {"script": SCRIPT, **{k: v for k, v in asdict(self).items() if v is not None}}
        return tomli_w.dumps(body)

    @classmethod
    def from_toml(cls, text: str) -> "Recipe":
        try:
            import tomllib
        except ImportError:  # Python 3.10
            import tomli as tomllib

        body = tomllib.loads(text)
        script = body.pop("script", SCRIPT)
        if script != SCRIPT:
            raise ValueError(f"this recipe is for {script}, not {SCRIPT}")
        unknown = sorted(set(body) - {f.name for f in fields(cls)})
        if unknown:
            raise ValueError(f"unknown recipe field(s) {unknown}")
        return cls(**body)


def also_fleets(text: str) -> tuple[str, int]:
    """``--also``'s ``SCENARIO:FLEETS`` (one suite scenario, a positive number of fleets)."""
    from marine_formation.scenarios import get_scenario

    name, _, count = str(text).partition(":")
    if not count.isdigit() or int(count) < 1:
        raise ValueError(f"--also takes SCENARIO:FLEETS with FLEETS >= 1, got {text!r}")
    get_scenario(name)
    return name, int(count)


def _default(f):
    return f.default_factory() if f.default_factory is not MISSING else f.default


def _type(f):
    base = f.type.split("|")[0].strip() if isinstance(f.type, str) else f.type
    return {"int": int, "float": float, "str": str, "list": str, "dict": json.loads, "bool": bool}.get(base, str)


def _text(value) -> str:
    return repr(value) if isinstance(value, float) else str(value)  # repr: the float exactly, back and forth


__all__ = ["ALGOS", "Recipe", "also_fleets"]
