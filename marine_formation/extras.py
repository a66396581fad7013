"""Optional dependencies, imported only when a feature needs them, with an error naming the extra."""

from __future__ import annotations

import importlib


class MissingExtra(ImportError):
    """An optional dependency is not installed; the message names the extra that brings it."""


def require(module: str, extra: str, feature: str):
    """``import module`` or a :class:`MissingExtra` that says which extra of marine-formation provides it."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingExtra(f"{feature} needs {module.split('.')[0]}: pip install 'marine-formation[{extra}]'") from exc


def require_matplotlib():
    """``matplotlib.pyplot`` on the Agg backend (unless running inline in a notebook), or an ImportError
    naming the ``plot`` extra."""
    matplotlib = require("matplotlib", "plot", "plotting")
    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg")
    return require("matplotlib.pyplot", "plot", "plotting")
