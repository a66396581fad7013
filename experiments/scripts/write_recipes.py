"""Write ``recipe.toml`` into each shipped policy folder from the command its metadata records: a
:class:`~recipe.Recipe` for the runs of ``baselines/train.py`` (``python baselines/train.py --recipe FILE`` reruns
it), the script and its arguments for the others (``torchrl_ppo.py``, ``rllib_ppo.py``, ``behaviour_cloning.py``,
``dagger.py``: rerun as ``python SCRIPT ARGS``). Runs of ``train.py`` write their own; this made the ones that
predate recipes.

    python experiments/scripts/write_recipes.py
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "baselines"))
from recipe import SCRIPT, Recipe  # noqa: E402

from marine_formation.zoo import POLICY_ROOT, command  # noqa: E402


def recipe_toml(command: str) -> str:
    words = shlex.split(command)
    script, argv = words[1], words[2:]
    if script == SCRIPT:
        return Recipe.from_args(argv).to_toml()
    import tomli_w

    return tomli_w.dumps({"script": script, "argv": argv})


def main() -> None:
    for folder in sorted(p for p in POLICY_ROOT.iterdir() if p.is_dir()):
        (folder / "recipe.toml").write_text(recipe_toml(command(folder)))
        print(folder.name)


if __name__ == "__main__":
    main()
