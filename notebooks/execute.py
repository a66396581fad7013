"""Execute the notebooks in place, so that the documentation site renders their outputs (``make notebooks``).

    python notebooks/execute.py [NAME.ipynb ...]

Full budgets (the notebooks' defaults, not the tests' tiny modes); the tests execute them on their own
(tests/test_notebook.py) and tests/test_docs.py checks that every committed notebook carries outputs.
"""

import sys
import time
from pathlib import Path

import nbclient
import nbformat

HERE = Path(__file__).resolve().parent


def execute(path: Path) -> float:
    start = time.perf_counter()
    nb = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(nb, timeout=1800, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}}).execute()
    nbformat.write(nb, path)
    return time.perf_counter() - start


if __name__ == "__main__":
    names = sys.argv[1:] or sorted(p.name for p in HERE.glob("*.ipynb"))
    for name in names:
        print(f"{name}: executed in {execute(HERE / name):.0f} s", flush=True)
