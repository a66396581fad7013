"""A batch of envs each playing one scenario of a mixture, drawn per episode: what the views step when
``scenario`` names several (:class:`~marine_formation.scenarios.ScenarioMixture`).

One :class:`~.task.FormationTask` per member holds the whole batch; env ``i`` lives in the member drawn at its
last reset, and each step advances every member over its own envs only (``FormationTask.step``'s ``active``),
so a step costs what the drawn envs cost plus one compiled call per member. Every output is gathered row by
row from the member that holds the env. The draw is the env's generator's first number at each reset, so a
seeded env replays its scenarios.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .config import FormationConfig
from .task import FormationTask

# what must agree across members: the views' spaces and episode lengths are read from them
_SHARED = {
    "n_vessels": lambda t: t.n_vessels, "obs_dim": lambda t: t.obs_dim, "model": lambda t: t.model.name,
    "action_mode": lambda t: t.resolved.action_mode, "decision_dt": lambda t: t.resolved.decision_dt,
    "max_episode_steps": lambda t: t.resolved.max_episode_steps,
}


class MixtureTask:
    """The :class:`FormationTask` interface over a scenario mixture (``config.resolved.mixture``)."""

    def __init__(self, config: FormationConfig, n_envs: int = 1, threads: bool | None = None):
        self.config, self.resolved = config, config.resolved
        self.mixture = self.resolved.mixture
        self.members = [FormationTask(c, n_envs, threads) for c in config.members()]
        first = self.members[0]
        for name, of in _SHARED.items():
            values = [of(t) for t in self.members]
            if any(v != values[0] for v in values):
                raise ValueError(f"the scenarios of a mixture must agree on {name}, got "
                                 f"{dict(zip(self.mixture.names, values))}")
        self.n_envs, self.n_vessels = first.n_envs, first.n_vessels
        self.model, self.mission, self.residual, self.labelled = first.model, first.mission, first.residual, \
            first.labelled
        self.max_cost_rate = first.max_cost_rate
        self.observe_scenario = self.resolved.observe_scenario
        self.obs_dim = first.obs_dim + (len(self.members) if self.observe_scenario else 0)
        self.member = np.zeros(self.n_envs, dtype=np.int64)  # the member holding each env
        self._rows = [np.zeros(self.n_envs, dtype=bool) for _ in self.members]
        self._rows[0][:] = True
        self.ready = np.zeros(self.n_envs, dtype=bool)

    # ----------------------------------------------------------------------------- which env is where
    def scenario_of(self, env: int) -> str:
        """The scenario env ``env`` plays this episode."""
        return self.mixture.names[self.member[env]]

    def scenarios(self) -> np.ndarray:
        """``(n_envs,)`` the scenario each env plays this episode (a new array of str)."""
        return np.array(self.mixture.names)[self.member]

    def _holder(self, env: int) -> FormationTask:
        return self.members[self.member[env]]

    def _gather(self, arrays: Sequence[np.ndarray]) -> np.ndarray:
        """Row ``i`` of ``arrays[member[i]]`` for every env (a new array)."""
        out = np.array(arrays[0], copy=True)
        for m in range(1, len(arrays)):
            if self._rows[m].any():
                out[self._rows[m]] = arrays[m][self._rows[m]]
        return out

    def _each(self, name: str) -> np.ndarray:
        return self._gather([getattr(t, name) for t in self.members])

    def _call(self, name: str) -> np.ndarray:
        return self._gather([getattr(t, name)() for t in self.members])

    # ---------------------------------------------------------------------------------- reset and step
    def reset(self, envs: Sequence[int] | None, rngs: Sequence[np.random.Generator], options: dict | None = None):
        """Draw each env's scenario from its generator, then reset it in that member (``FormationTask.reset``)."""
        envs = np.arange(self.n_envs) if envs is None else np.asarray(envs, dtype=np.int64)
        drawn = np.array([self.mixture.draw(rng) for rng in rngs], dtype=np.int64)
        self.member[envs] = drawn
        for m, task in enumerate(self.members):
            self._rows[m] = self.member == m
            mine = np.flatnonzero(drawn == m)
            if mine.size:
                task.reset(envs[mine], [rngs[k] for k in mine], options)
        self.ready[envs] = True

    def check_actions(self, actions) -> np.ndarray:
        return self.members[0].check_actions(actions)

    def step(self, actions, active: np.ndarray | None = None) -> None:
        self._step(self.check_actions(actions), active)

    def step_checked(self, actions: np.ndarray, active: np.ndarray | None = None) -> None:
        self.step(actions, active)

    def _step(self, actions: np.ndarray, active: np.ndarray | None) -> None:
        envs = np.arange(self.n_envs) if active is None else np.asarray(active, dtype=np.int64)
        if not self.ready[envs].all():
            raise RuntimeError("step() called before reset(): reset the env first")
        for m, task in enumerate(self.members):
            mine = envs[self._rows[m][envs]]
            if mine.size:
                task._step(actions, None if mine.size == self.n_envs else mine)

    # ----------------------------------------------------------------------------------------- outputs
    def observations(self) -> np.ndarray:
        obs = self._call("observations")
        if not self.observe_scenario:
            return obs
        one_hot = np.zeros((self.n_envs, self.n_vessels, len(self.members)), dtype=np.float32)
        one_hot[np.arange(self.n_envs), :, self.member] = 1.0
        return np.concatenate([obs, one_hot], axis=2)

    def rewards(self) -> np.ndarray:
        return self._call("rewards")

    def measurements(self) -> np.ndarray:
        return self._call("measurements")

    def expert_actions(self) -> np.ndarray:
        return self._call("expert_actions")

    def state(self) -> np.ndarray:
        """Each env's state from its member, the hazard block zero-padded to the largest member's."""
        states = [t.state() for t in self.members]
        width = max(s.shape[1] for s in states)
        return self._gather([np.pad(s, ((0, 0), (0, width - s.shape[1]))) for s in states])

    def slots(self):
        return self._holder(0).slots()

    def errors(self):
        pairs = [t.errors() for t in self.members]
        return self._gather([p[0] for p in pairs]), self._gather([p[1] for p in pairs])

    def infos(self) -> dict[str, np.ndarray]:
        per_member = [t.infos() for t in self.members]
        info = self._union(per_member)
        info["scenario"] = self.scenarios()
        return info

    def hazard_infos(self) -> dict[str, np.ndarray]:
        return self._union([t.hazard_infos() for t in self.members])

    def _union(self, per_member: list[dict]) -> dict[str, np.ndarray]:
        """Every key of any member, gathered; a member without it (no hazards) gives no hit and no hazard (inf)."""
        keys = list(dict.fromkeys(k for info in per_member for k in info))
        out = {}
        for key in keys:
            template = next(info[key] for info in per_member if key in info)
            fill = False if template.dtype == bool else np.inf
            out[key] = self._gather([info.get(key, np.full_like(template, fill)) for info in per_member])
        return out

    def episode_metrics(self, env: int) -> dict[str, float]:
        return self._holder(env).episode_metrics(env)

    terminated = property(lambda self: self._each("terminated"))
    truncated = property(lambda self: self._each("truncated"))
    collided = property(lambda self: self._each("collided"))
    lost = property(lambda self: self._each("lost"))
    diverged = property(lambda self: self._each("diverged"))
    steps = property(lambda self: self._each("steps"))
    separation = property(lambda self: self._each("separation"))
    action_clipped = property(lambda self: self._each("action_clipped"))
    tau_applied = property(lambda self: self._each("tau_applied"))
    tau_base_used = property(lambda self: self._each("tau_base_used"))

    @property
    def sim(self):
        """The simulator of the member that holds env 0 (what rendering and single-env callers read)."""
        return self._holder(0).sim

    @property
    def loop(self):
        """The closed loop of the member that holds env 0."""
        return self._holder(0).loop

    @property
    def hazards(self):
        """The hazards of the member that holds env 0 (what rendering reads)."""
        return self._holder(0).hazards

    @property
    def base(self):
        return self._holder(0).base


def make_task(config: FormationConfig, n_envs: int = 1, threads: bool | None = None):
    """The task of ``config``: a :class:`FormationTask`, or a :class:`MixtureTask` for a scenario mixture."""
    if config.resolved.mixture is None:
        return FormationTask(config, n_envs, threads)
    return MixtureTask(config, n_envs, threads)
