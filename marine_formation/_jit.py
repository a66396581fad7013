"""Numba settings shared by every compiled kernel, and where their on-disk cache lives.

Kernels are compiled once per machine and cached on disk (``cache=True``). Numba
writes the cache next to the sources (``__pycache__``) or, where that is read-only,
in the user's cache folder. In a container run as a non-root user both can be
read-only: then the cache goes to a private folder under the system's temporary
directory, or, if none can be made, caching is turned off (kernels compile in every
process). Either fallback is announced by one warning. ``NUMBA_CACHE_DIR`` chooses the
folder explicitly and is always respected.

Numba unpickles the index files it finds in its cache folder, so a folder that another
user could have made or written is never used: the temporary-directory fallback is used
only if it is a real directory (not a symlink), owned by this user and closed to
everyone else (mode 0700, checked with ``lstat``); otherwise a fresh private folder is
made for this process (``tempfile.mkdtemp``), which caches nothing across processes but
trusts nothing.

Before that cache, every kernel is looked up among the kernels shipped with the package
(``marine_formation/_shipped.py``: compiled when the wheel is built, each file checked
against the SHA-256 its build recorded). They are compiled for numba's ``generic`` CPU,
so that one build serves every machine of an architecture; to keep them usable, the
package compiles for that CPU too unless told otherwise (:func:`_portable_target`).
"""

from __future__ import annotations

import os
import stat
import tempfile
import warnings
from pathlib import Path

import numba
import numpy as np

from ._shipped import KERNELS, KernelCache

_PACKAGE = Path(__file__).resolve().parent


def _portable_target() -> str:
    """The CPU this process compiles for: ``generic`` (the architecture's baseline, as the shipped kernels are), or
    what ``NUMBA_CPU_NAME`` names, or the host's with ``MARINE_FORMATION_KERNELS=compile``.

    numba has one CPU target per process, made when it first compiles or loads a kernel; setting its CPU name
    later would key host code as generic in every cache. So the name is set only while that target does not exist
    yet (else the process keeps its host CPU, and the kernels compile). Numba code of the user's own in the same
    process is compiled for the baseline too: the package's scalar kernels run within 10 % of host-compiled ones
    (``experiments/scripts/cpu_target.py``), vectorised user code can lose more (``NUMBA_CPU_NAME=host`` opts
    out)."""
    from numba.core import config
    from numba.core.registry import cpu_target

    if config.CPU_NAME is not None:  # the user's choice (NUMBA_CPU_NAME), "host" included
        return config.CPU_NAME
    if KERNELS == "compile" or "_toplevel_target_context" in vars(cpu_target):
        return "host"
    # set on the config module, not in os.environ: numba's reload keeps values set there while the environment's
    # NUMBA_ variables do not change
    config.CPU_NAME, config.CPU_FEATURES = "generic", ""
    return "generic"


CPU = _portable_target()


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


def _uid() -> int:
    return os.getuid() if hasattr(os, "getuid") else 0


def _is_private(folder: Path) -> bool:
    """``folder`` is a directory, not a symlink, owned by this user, with no permission for group or others."""
    try:
        st = os.lstat(folder)
    except OSError:
        return False
    return stat.S_ISDIR(st.st_mode) and st.st_uid == _uid() and not st.st_mode & 0o077


def private_cache_folder(tmp: str | Path | None = None) -> tuple[Path, bool]:
    """``(folder, shared across processes)``: this user's cache folder under the temporary directory, made
    with mode 0700 if missing and used only if :func:`_is_private`; else a fresh ``mkdtemp`` folder (False),
    removed when the process exits (it caches nothing another process could use)."""
    tmp = Path(tmp or tempfile.gettempdir())
    folder = tmp / f"marine_formation-numba-cache-{_uid()}"
    try:
        os.mkdir(folder, 0o700)
    except FileExistsError:
        pass
    except OSError:
        return _own_folder(tmp), False
    if _is_private(folder):
        return folder, True
    return _own_folder(tmp), False


def _own_folder(tmp: Path) -> Path:
    import atexit
    import shutil

    folder = Path(tempfile.mkdtemp(prefix="marine_formation-numba-", dir=tmp))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    return folder


def _choose_cache() -> tuple[bool, str | None]:
    """``(cache enabled, folder or None for numba's own choice)``."""
    if numba.config.CACHE_DIR:
        return True, numba.config.CACHE_DIR
    if _writable(_PACKAGE / "__pycache__") or _writable(_user_cache()):
        return True, None
    try:
        fallback, shared = private_cache_folder()
    except OSError:
        fallback, shared = None, False
    if fallback is not None and _writable(fallback):
        numba.config.CACHE_DIR = str(fallback)
        why = ("" if shared else f"; {Path(tempfile.gettempdir()) / f'marine_formation-numba-cache-{_uid()}'} is "
               "not a private folder of this user (symlink, another owner or open permissions), so this process "
               "caches in a fresh folder of its own")
        warnings.warn(f"marine_formation: the package folder and {_user_cache()} are read-only; compiled kernels are "
                      f"cached in {fallback}{why} (set NUMBA_CACHE_DIR to choose another folder)", RuntimeWarning,
                      stacklevel=3)
        return True, str(fallback)
    warnings.warn("marine_formation: no writable folder for numba's kernel cache (package folder, "
                  f"{_user_cache()}, the temporary directory); kernels are compiled in every process. Set "
                  "NUMBA_CACHE_DIR to a writable folder to cache them.", RuntimeWarning, stacklevel=3)
    return False, None


CACHE, CACHE_DIR = _choose_cache()


def _tolerate_foreign_index_entries() -> None:
    """A kernel's cache index lists every specialization compiled for it, keyed by argument types. A controller
    registered from a user's module (docs/extending.md) adds keys whose NamedTuple type names that module, and
    numba's loader then raises ``ModuleNotFoundError`` in every process that cannot import it, for every variant
    of the kernel. For this package's kernels, such an index is read as empty instead: the process compiles what
    it needs and rewrites the index (the user's process recompiles its own variant in turn), with one warning."""
    from numba.core import caching

    load = caching.IndexDataCacheFile._load_index
    if getattr(load, "_marine_formation", False):
        return

    def _load_index(self):
        try:
            return load(self)
        except (ImportError, AttributeError) as exc:
            if "marine_formation" not in str(self._index_path) and not (
                    CACHE_DIR and str(self._index_path).startswith(str(CACHE_DIR))):
                raise
            warnings.warn(f"marine_formation: the kernel cache index {self._index_path} names a type this process "
                          f"cannot import ({exc}); its kernels are compiled again here", RuntimeWarning, stacklevel=2)
            return {}

    _load_index._marine_formation = True
    caching.IndexDataCacheFile._load_index = _load_index


_tolerate_foreign_index_entries()

#: Options of every kernel. ``error_model="numpy"``: a division by zero gives inf/NaN (caught by the guard)
#: instead of raising inside compiled code. ``cache``: looked up among the shipped kernels, then in the on-disk
#: cache (:func:`njit`).
#: No ``fastmath``: with reassociation or reciprocal approximation, LLVM rounds a kernel differently where it is
#: inlined into another (a kernel compiled in this process and the same kernel loaded from a cache then gave
#: last-bit differences); IEEE arithmetic gives one result for one source. On the generic CPU it cost 5-10 % of
#: RK4 throughput, within the machine's run-to-run spread (both measured in experiments/engine-log.md).
JIT = dict(cache=True, nogil=True, error_model="numpy", _nrt=False, no_cfunc_wrapper=True)

#: Options of the kernels that only compiled code calls: no Python wrapper (it would unbox every array of their
#: tuple arguments, compiled for nothing: measured in docs/architecture.md, "Compile time").
INNER = dict(JIT, no_cpython_wrapper=True)


def njit(*args, **options):
    """``numba.njit`` for the package's kernels: with ``cache=True``, a kernel is looked up among the shipped
    kernels first (``_shipped.KernelCache``), then in numba's on-disk cache where one is
    writable (``CACHE``), and compiled kernels are saved only there. Used as ``@njit(**JIT)`` or
    ``njit(**JIT)(function)``."""
    cached = options.pop("cache", False)

    def decorate(function):
        dispatcher = numba.njit(**options)(function)
        if cached:
            # what numba's enable_caching() sets; a kernel neither tier has is announced before numba compiles it
            dispatcher._cache = KernelCache(dispatcher.py_func, CACHE, on_miss=announce_compiling)
        return dispatcher

    if args:  # @njit without options
        return decorate(*args)
    return decorate


def kernel_record(record):
    """``record`` (an array, or a tuple or NamedTuple of them, nested) with every array C-contiguous and writable.

    A kernel is compiled once per argument *type*, and numba's array type includes the layout and the
    read-only flag: a read-only model matrix, or a strided view, would compile a second specialization
    the first time a copy, a pickle or an autoreset hands the kernel a writable or contiguous one (and two
    specializations of one kernel may round differently in the last bit). Every record is normalised here,
    once, where it is built; an array already in that form is returned as it is (shared, not copied).
    """
    if isinstance(record, np.ndarray):
        return np.require(record, requirements=("C", "W"))
    if isinstance(record, tuple):
        items = [kernel_record(x) for x in record]
        return type(record)._make(items) if hasattr(record, "_fields") else tuple(items)
    return record


def signature_counts() -> dict[str, int]:
    """``{module.function: compiled specializations}`` of every kernel of the package loaded so far (compiled in
    this process or loaded from the cache): what ``tests/test_compile.py`` counts."""
    import sys

    from numba.core.registry import CPUDispatcher

    counts = {}
    for name, module in list(sys.modules.items()):
        if name.split(".")[0] != "marine_formation" or module is None:
            continue
        for attr, value in vars(module).items():
            if isinstance(value, CPUDispatcher) and value.__module__ == name:
                counts[f"{name}.{attr}"] = len(value.signatures)
    return counts


#: The measured cost of an empty cache with no shipped kernels (``marine-formation bench``, 2 cores): what the
#: one-line notice says.
COLD_START = "about 22 s for the first env, 5-8 s for each further base controller, on 2 cores"


def announce_compiling(seconds: str = COLD_START) -> None:
    """One line on standard error, once per process, when a kernel is about to be compiled: found neither among the
    shipped kernels nor in the on-disk cache (``_shipped.KernelCache`` calls it on such a miss)."""
    global _ANNOUNCED
    if _ANNOUNCED:
        return
    _ANNOUNCED = True
    where = "cached for later processes" if CACHE else "not cached (see the warning above)"
    import sys

    print(f"marine_formation: compiling its numba kernels on first use ({seconds}; once, {where}; a wheel or "
          "`python -m marine_formation.precompile` ships them compiled)", file=sys.stderr)


_ANNOUNCED = False
