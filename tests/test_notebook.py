"""The notebooks execute from top to bottom."""

from pathlib import Path

import nbclient
import nbformat

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "01_quickstart.ipynb"


def _execute(name: str) -> tuple[str, list]:
    """Run a notebook top to bottom; its printed text and its outputs (none of them an error)."""
    path = NOTEBOOK.parent / name
    nb = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not any(o.get("output_type") == "error" for o in outputs)
    return "".join(o.get("text", "") for o in outputs), outputs


def test_quickstart_notebook_executes():
    text, _ = _execute("01_quickstart.ipynb")
    assert "final position errors" in text


def test_benchmark_notebook_executes():
    text, outputs = _execute("02_benchmark.ipynb")
    assert "against the reference" in text and "formation_rms_settled" in text
    assert any("image/png" in o.get("data", {}) for o in outputs)


def test_residual_rl_notebook_executes_in_a_tiny_mode(monkeypatch):
    monkeypatch.setenv("MF_NOTEBOOK_TIMESTEPS", "256")
    monkeypatch.setenv("MF_NOTEBOOK_SECONDS", "30")
    text, _ = _execute("03_residual_rl.ipynb")
    assert "paired difference to the base" in text and "validation late formation RMS" in text


def test_imitation_notebook_executes_in_a_tiny_mode(monkeypatch):
    monkeypatch.setenv("MF_NOTEBOOK_EPISODES", "2")
    monkeypatch.setenv("MF_NOTEBOOK_SECONDS", "30")
    text, outputs = _execute("04_imitation.ipynb")
    assert "reference scores" in text and "DAgger: normalised score" in text
    assert any("image/png" in o.get("data", {}) for o in outputs)
