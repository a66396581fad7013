"""The README: a product page (at most 200 lines and 12,000 characters), whose quickstart runs as written and
whose lists of envs, scenarios, controllers and policy families are the registries' (``marine_formation.catalogue``)."""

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


def test_the_readme_is_a_product_page_with_the_registries_lists():
    from marine_formation import catalogue

    text = README.read_text()
    assert text.count("\n") <= 200 and len(text) <= 12_000, (text.count("\n"), len(text))
    for name in catalogue.SECTIONS:
        assert catalogue.block(name) in text, f"README's {name} list is not the registry's: python -m marine_formation.catalogue"
    for link in re.findall(r"\]\(((?:docs|experiments|marine_formation)/[^)#]+)", text):
        assert (README.parent / link).exists(), link


def test_compatibility_table_is_what_this_suite_runs_on():
    """The main suite's rows of docs/libraries.md's compatibility table (the Makefile pins these versions; the
    RLlib and TorchRL rows are checked in their venvs, tests/compat)."""
    from compatibility import check, table

    assert {"Gymnasium", "Gymnasium (ray's pin)", "PettingZoo", "Stable-Baselines3", "SuperSuit", "RLlib (`ray[rllib]`)",
            "Ray (core)", "TorchRL", "Minari"} == set(table())
    for library, dist in [("Gymnasium", "gymnasium"), ("PettingZoo", "pettingzoo"), ("Stable-Baselines3",
                          "stable-baselines3"), ("SuperSuit", "supersuit"), ("Ray (core)", "ray"), ("Minari", "minari")]:
        check(library, dist)
