"""Numba settings shared by every compiled kernel, and where their on-disk cache lives.

Kernels are compiled once per machine and cached on disk (``cache=True``). Numba
writes the cache next to the sources (``__pycache__``) or, where that is read-only,
in the user's cache folder. In a container run as a non-root user both can be
read-only: then the cache goes to a folder under the system's temporary directory,
or, if none is writable, caching is turned off (kernels compile in every process).
Either fallback is announced by one warning. ``NUMBA_CACHE_DIR`` chooses the folder
explicitly and is always respected.
"""

from __future__ import annotations

import os
import tempfile
import warnings
from pathlib import Path

import numba

_PACKAGE = Path(__file__).resolve().parent


def _writable(folder: Path) -> bool:
    """Whether files can be created in ``folder`` (made if missing); tried, not guessed from mode bits."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def _user_cache() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "numba"


def _choose_cache() -> tuple[bool, str | None]:
    """``(cache enabled, folder or None for numba's own choice)``."""
    if numba.config.CACHE_DIR:
        return True, numba.config.CACHE_DIR
    if _writable(_PACKAGE / "__pycache__") or _writable(_user_cache()):
        return True, None
    fallback = Path(tempfile.gettempdir()) / f"marine_formation-numba-cache-{os.getuid() if hasattr(os, 'getuid') else 0}"
    if _writable(fallback):
        numba.config.CACHE_DIR = str(fallback)
        warnings.warn(f"marine_formation: the package folder and {_user_cache()} are read-only; compiled kernels are "
                      f"cached in {fallback} (set NUMBA_CACHE_DIR to choose another folder)", RuntimeWarning,
                      stacklevel=3)
        return True, str(fallback)
    warnings.warn("marine_formation: no writable folder for numba's kernel cache (package folder, "
                  f"{_user_cache()}, {fallback}); kernels are compiled in every process. Set NUMBA_CACHE_DIR to a "
                  "writable folder to cache them.", RuntimeWarning, stacklevel=3)
    return False, None


CACHE, CACHE_DIR = _choose_cache()

#: Options of every kernel. ``error_model="numpy"``: a division by zero gives inf/NaN (caught by the guard)
#: instead of raising inside compiled code.
JIT = dict(cache=CACHE, nogil=True, error_model="numpy")

# Reassociation, contraction and approximate functions in the dynamics: +33 % RK4 throughput (bench). NaN and
# inf keep their IEEE meaning ("nnan"/"ninf" are left out) so the divergence guard sees them.
FAST_JIT = dict(JIT, fastmath={"nsz", "arcp", "contract", "afn", "reassoc"})


def announce_cold_cache(dispatcher, seconds: str = "30-50 s") -> None:
    """One line on standard error when ``dispatcher``'s cache index does not exist yet: the first use compiles."""
    cache = getattr(dispatcher, "_cache", None)
    cache_file = getattr(cache, "_cache_file", cache)  # numba >= 0.57 keeps the index path on the cache file
    index = getattr(cache_file, "_index_path", None)
    if CACHE and index is not None and os.path.exists(index):
        return
    where = "cached for later processes" if CACHE else "not cached (see the warning above)"
    import sys

    print(f"marine_formation: compiling its numba kernels on first use ({seconds} on 2 cores, once; {where})",
          file=sys.stderr)
