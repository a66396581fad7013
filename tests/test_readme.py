"""The README's quickstart runs as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_quickstart_runs():
    block = re.search(r"## Quickstart\n\n(?:<!--.*?-->\n)?```python\n(.*?)```", README.read_text(), re.S).group(1)
    namespace: dict = {}
    exec(compile(block, str(README), "exec"), namespace)
    env = namespace["env"]
    assert env.agents == []  # the expert's episode ran to its end
    errors = [namespace["infos"][a]["position_error"] for a in env.possible_agents]
    assert max(errors) < 1.0  # the expert holds the formation within a metre by the end


def test_compatibility_table_is_what_this_suite_runs_on():
    """The main suite's rows of the README's compatibility table (the Makefile pins these versions; the
    RLlib and TorchRL rows are checked in their venvs, tests/compat)."""
    from compatibility import check, table

    assert {"Gymnasium", "Gymnasium (ray's pin)", "PettingZoo", "Stable-Baselines3", "SuperSuit", "RLlib (`ray[rllib]`)",
            "Ray (core)", "TorchRL", "Minari"} == set(table())
    for library, dist in [("Gymnasium", "gymnasium"), ("PettingZoo", "pettingzoo"), ("Stable-Baselines3",
                          "stable-baselines3"), ("SuperSuit", "supersuit"), ("Ray (core)", "ray"), ("Minari", "minari")]:
        check(library, dist)
