"""The README's quickstart runs as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_quickstart_runs():
    block = re.search(r"## Quickstart\n\n```python\n(.*?)```", README.read_text(), re.S).group(1)
    namespace: dict = {}
    exec(compile(block, str(README), "exec"), namespace)
    env = namespace["env"]
    assert env.agents == []  # the expert's episode ran to its end
    errors = [namespace["infos"][a]["position_error"] for a in env.possible_agents]
    assert max(errors) < 1.0  # the expert holds the formation within a metre by the end
