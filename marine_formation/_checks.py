"""Validation of user input, in one place: each check names the bad value and what is allowed."""

from __future__ import annotations

import math
import os
import tempfile
from numbers import Integral, Real
from pathlib import Path

import numpy as np

from .defaults import MAX_EPISODE_STEPS

MAX_SEED = 2**32 - 1  # the largest seed a command takes (numpy's legacy seeding bound, which SB3's VecEnv.seed inherits)


def short(value, limit: int = 60) -> str:
    """``repr(value)`` on one line, cut to ``limit`` characters: a message never echoes a megabyte of user input."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def integer(name: str, value, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an int (bools, NaN and non-whole numbers rejected) in ``[minimum, maximum]``."""
    ok = isinstance(value, (Integral, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not ok and isinstance(value, (Real, np.floating)) and not isinstance(value, (bool, np.bool_)):
        ok = math.isfinite(value) and float(value).is_integer()
    if not ok or (minimum is not None and int(value) < minimum) or (maximum is not None and int(value) > maximum):
        bound = "" if minimum is None else f" >= {minimum}"
        bound += "" if maximum is None else f"{' and' if bound else ''} <= {maximum}"
        raise ValueError(f"{name} must be an integer{bound}, got {value!r}")
    return int(value)


def boolean(name: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def _bounds(minimum: float, strict: bool, maximum: float) -> str:
    rel = ">" if strict else ">="
    text = "" if minimum == -math.inf else f" {rel} {minimum:g}"
    return text + ("" if maximum == math.inf else f"{' and' if text else ''} <= {maximum:g}")


def is_bool(value) -> bool:
    return isinstance(value, (bool, np.bool_)) or (isinstance(value, np.ndarray) and value.dtype == bool)


def number(name: str, value, minimum: float = -math.inf, strict: bool = False, allow_none: bool = False,
           maximum: float = math.inf):
    """A finite float ``> minimum`` (``strict``) or ``>= minimum``, and ``<= maximum``; booleans and strings
    refused; None passes through if ``allow_none``."""
    if value is None and allow_none:
        return None
    try:
        ok = not isinstance(value, (bool, str, np.bool_, complex, np.complexfloating)) and math.isfinite(float(value))
    except (TypeError, ValueError):
        ok = False
    if ok:
        v = float(value)
        ok = (v > minimum if strict else v >= minimum) and v <= maximum
    if not ok:
        raise ValueError(f"{name} must be a finite number{_bounds(minimum, strict, maximum)}, got {value!r}")
    return float(value)


def positive(name: str, value, allow_none: bool = False, maximum: float = math.inf):
    return number(name, value, 0.0, strict=True, allow_none=allow_none, maximum=maximum)


def vector(name: str, value, n: int, minimum=-math.inf, strict: bool = False, unit: str = "",
           maximum=math.inf) -> np.ndarray:
    """``n`` finite real numbers (a scalar is broadcast) above ``minimum`` and at most ``maximum`` (each a number or
    ``n`` numbers), as a new float64 array; booleans, strings and complex numbers refused."""
    try:
        if isinstance(value, str) or is_bool(value) or (isinstance(value, (list, tuple)) and any(
                is_bool(x) or isinstance(x, (str, complex)) for x in value)):
            raise ValueError
        raw = np.asarray(value)
        if raw.dtype.kind not in "iuf":
            raise ValueError
        arr = np.broadcast_to(raw.astype(np.float64), (n,)).copy()
        ok = (np.isfinite(arr).all() and (np.all(arr > minimum) if strict else np.all(arr >= minimum))
              and np.all(arr <= maximum))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        def listed(x):
            return " [" + ", ".join(f"{v:.4g}" for v in np.ravel(x)) + "]"

        low = minimum if np.ndim(minimum) == 0 else -math.inf
        top = maximum if np.ndim(maximum) == 0 else math.inf
        bound = _bounds(low, strict, top)
        if np.ndim(minimum):
            bound += f"{' and' if bound else ''} {'>' if strict else '>='}{listed(minimum)}"
        if np.ndim(maximum):
            bound += f"{' and' if bound else ''} <={listed(maximum)}"
        raise ValueError(f"{name} must be {n} finite numbers{bound}{' ' + unit if unit else ''}, got {short(value)}")
    return arr


def choice(name: str, value, options):
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"{name} must be one of {list(options)}, got {value!r}")
    return value


def value_range(owner: str, name: str, value, low=-math.inf, high=math.inf,
                allow_inf: bool = False) -> tuple[float, float]:
    """A ``(low, high)`` pair inside ``[low, high]`` (with ``allow_inf``, ``high`` may be infinite)."""
    try:
        if isinstance(value, str) or any(is_bool(x) or isinstance(x, str) for x in value):
            raise ValueError
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} must be a (low, high) pair, got {value!r}") from None
    if not (np.isfinite(lo) and (np.isfinite(hi) or allow_inf and hi == math.inf) and low <= lo <= hi <= high):
        raise ValueError(f"{owner}.{name} must satisfy {low} <= low <= high <= {high}, got {value!r}")
    return lo, hi


def finite_array(value, shape: tuple[int, ...], name: str) -> np.ndarray:
    """``value`` as a finite float64 array of ``shape``: real numbers only (booleans, complex numbers and strings
    are refused, not cast)."""
    arr = real_array(name, value)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0].tolist()
        raise ValueError(f"{name} must be finite, got {arr[tuple(bad)]!r} at index {bad}")
    return arr


def rate_ratio(slow_name: str, slow: float, fast_name: str, fast: float) -> int:
    """How many ``fast`` periods make one ``slow`` period, or an error if it is not a whole number."""
    fast = positive(fast_name, fast)
    slow = positive(slow_name, slow)
    ratio = slow / fast
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ValueError(f"{slow_name} ({slow} s) must be a whole multiple of {fast_name} ({fast} s)")
    return n


def seed(value):
    """A seed for ``numpy.random.default_rng``/Gymnasium: None or an int >= 0 (numpy integers accepted)."""
    if value is None:
        return None
    return integer("seed", value, 0)


class UsageError(ValueError):
    """A user error found by a command-line tool: printed as one line naming the flag, without a traceback."""


def path_flag(flag: str, value) -> Path:
    """``value`` as a path the system can look up, or a :class:`UsageError` naming ``flag`` (a name longer than
    the file system takes, ENAMETOOLONG, or a NUL byte); whether it exists is the caller's question."""
    path = Path(value)
    try:
        os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        pass
    except (OSError, ValueError) as exc:
        raise UsageError(f"{flag} {short(str(value))}: {getattr(exc, 'strerror', None) or exc}") from None
    return path


def writable_folder(flag: str, folder) -> Path:
    """``folder`` if files can be written there (tried with a file, in the folder made if missing), or a
    :class:`UsageError` naming ``flag``. The folders the try made are removed again: a refused run leaves
    nothing behind, and the run makes its output folder when it writes."""
    folder = path_flag(flag, folder)
    made = [p for p in (folder, *folder.parents) if not os.path.lexists(p)]
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise UsageError(f"{flag} {short(str(folder))}: cannot write there ({exc.strerror or exc})") from None
    finally:
        for p in made:  # innermost first
            try:
                p.rmdir()
            except OSError:
                break
    return folder


def real_array(name: str, value) -> np.ndarray:
    """``value`` as a float64 array if it holds real numbers (integers or floats); strings, booleans, complex
    numbers and objects are refused rather than parsed or truncated."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raw = None
    if raw is None or raw.dtype.kind not in "iuf":
        kind = "nothing" if value is None else type(value).__name__ if raw is None else f"dtype {raw.dtype}"
        raise ValueError(f"{name} must hold real numbers (int or float), got {kind}: {short(value, 80)}")
    return raw.astype(np.float64)


def flags_at_least(**flags: tuple[int, int]) -> None:
    """Each command-line count ``--name`` (given as ``name=(value, minimum)``, ``_`` for ``-``) at least its
    minimum, or a :class:`UsageError` naming the flag."""
    for name, (value, low) in flags.items():
        if value < low:
            raise UsageError(f"--{name.replace('_', '-')} must be at least {low}, got {value}")


def episode_flags(seconds: float, decision_dt: float, max_steps: int | None = None) -> None:
    """``--seconds`` and ``--decision-dt``: finite and positive, an episode at least one decision long and at
    most ``max_steps`` decisions (the env's ``max_episode_steps`` bound by default)."""
    max_steps = MAX_EPISODE_STEPS if max_steps is None else max_steps
    for flag, value in (("--seconds", seconds), ("--decision-dt", decision_dt)):
        if not (math.isfinite(value) and value > 0):
            raise UsageError(f"{flag} must be a finite number of seconds > 0, got {value}")
    if seconds < decision_dt:
        raise UsageError(f"--seconds ({seconds:g}) must be at least --decision-dt ({decision_dt:g})")
    if seconds / decision_dt > max_steps:
        raise UsageError(f"--seconds ({seconds:g}) over --decision-dt ({decision_dt:g}) makes "
                         f"{seconds / decision_dt:.3g} decision steps; at most {max_steps:g} are allowed")
