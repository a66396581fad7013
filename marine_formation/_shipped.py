"""The kernels shipped with the package, and the cache that finds them before numba's own.

``python -m marine_formation.precompile`` compiles every kernel variant a user meets (each env id, every built-in
base controller, the runner) for numba's ``generic`` CPU and writes numba's cache files into
``marine_formation/_kernels/``, beside ``manifest.json``: the numba version, the code generator numba keys its
entries by (target triple, CPU name, features), and the SHA-256 of every file. The wheel's build runs it
(``setup.py``), and so does ``make setup`` in a clone. A kernel is then loaded, not compiled: the first step of an
env takes a few seconds from a fresh install instead of half a minute (``marine-formation bench``).

Trust: numba unpickles its cache files, so a shipped file is read only if its bytes have the SHA-256 the build
recorded in the manifest (a file changed or added since is ignored, with one warning); it is never written. A
kernel whose sources have changed since the build (the stamp is its file's hash and the hash of every source of
the package: :func:`sources_fingerprint`), a kernel
variant the build did not compile (a controller of the user's own), another numba version or another CPU
target finds nothing here and is compiled, then cached in numba's folder as before (:mod:`marine_formation._jit`).
``MARINE_FORMATION_KERNELS=generic`` (or ``compile``) ignores the shipped kernels altogether.
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import os
import pickle
import warnings
from pathlib import Path

import numba
from numba.core.caching import (CompileResultCacheImpl, FunctionCache, IndexDataCacheFile, _CacheLocator,
                                _SourceFileBackedLocatorMixin)

#: ``MARINE_FORMATION_KERNELS``: ``shipped`` (the default: the shipped kernels, else compiled for the generic CPU),
#: ``generic`` (the shipped kernels ignored: every kernel compiled here for the generic CPU, as the build does) or
#: ``compile`` (ignored, and compiled for this machine's CPU, numba's default: to profile native code).
KERNEL_SOURCES = ("shipped", "generic", "compile")
KERNELS = os.environ.get("MARINE_FORMATION_KERNELS", "").strip().lower() or "shipped"
if KERNELS not in KERNEL_SOURCES:
    raise ValueError(f"MARINE_FORMATION_KERNELS must be one of {', '.join(KERNEL_SOURCES)} (or unset), got "
                     f"{os.environ['MARINE_FORMATION_KERNELS']!r}")

PACKAGE = Path(__file__).resolve().parent
FOLDER = PACKAGE / "_kernels"
MANIFEST = FOLDER / "manifest.json"
FORMAT = 1


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def package_sources() -> dict[str, str]:
    """The SHA-256 of every Python source of the package, by its path in it."""
    return {p.relative_to(PACKAGE).as_posix(): sha256(p.read_bytes()) for p in sorted(PACKAGE.rglob("*.py"))}


@functools.lru_cache(maxsize=None)
def sources_fingerprint() -> str:
    """One hash of every source of the package that compiles kernels (those that call ``njit``). numba keys a
    cached kernel by its own file's hash only, so a kernel whose callee in another module changed would load stale
    (an edited ``hazards/outputs.py`` under the cached ``envs/outputs.py:task_step``); both tiers key by this too,
    so an edit to any kernel's module compiles every kernel afresh."""
    kernels = {name: digest for name, digest in package_sources().items()
               if b"njit" in (PACKAGE / name).read_bytes()}
    return sha256(json.dumps(kernels, sort_keys=True).encode())


@functools.lru_cache(maxsize=None)
def manifest() -> dict | None:
    """The shipped manifest, or None where there is none, it is unreadable, or it was built for another numba,
    or ``MARINE_FORMATION_KERNELS=compile``."""
    if KERNELS != "shipped":
        return None
    try:
        data = json.loads(MANIFEST.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("numba") != numba.__version__ \
            or not isinstance(data.get("files"), dict):
        return None
    return data


@functools.lru_cache(maxsize=None)
def _warn_once(path: str) -> None:
    warnings.warn(f"marine_formation: the shipped kernel file {path} does not match the SHA-256 its build recorded; "
                  "it is ignored and its kernels are compiled", RuntimeWarning, stacklevel=4)


def verified_bytes(path: str | Path) -> bytes | None:
    """The bytes of a shipped file if the manifest lists it with their SHA-256, else None."""
    data = manifest()
    if data is None:
        return None
    path = Path(path)
    try:
        rel = path.relative_to(FOLDER).as_posix()
    except ValueError:
        return None
    expected = data["files"].get(rel)
    if expected is None:
        return None
    try:
        raw = path.read_bytes()
    except OSError:
        return None
    if sha256(raw) != expected:
        _warn_once(str(path))
        return None
    return raw


class _ShippedLocator(_SourceFileBackedLocatorMixin, _CacheLocator):
    """The shipped folder of a package source file (``_kernels/<its folder in the package>``); the source stamp and
    the file names are numba's own (its content hash; ``module.qualname-line.pyXY``)."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        try:
            rel = Path(py_file).resolve().parent.relative_to(PACKAGE)
        except ValueError:
            rel = Path("_outside")
        self._cache_path = str(FOLDER / rel)

    def get_cache_path(self):
        return self._cache_path

    @classmethod
    def from_function(cls, py_func, py_file):
        return cls(py_func, py_file)  # never written: no writable folder needed


class _ShippedImpl(CompileResultCacheImpl):
    _locator_classes = [_ShippedLocator]


class _ShippedFile(IndexDataCacheFile):
    """numba's index and data files, read from verified bytes only and never written."""

    def _load_index(self):
        raw = verified_bytes(self._index_path)
        if raw is None:
            return {}
        stream = io.BytesIO(raw)
        if pickle.load(stream) != self._version:
            return {}
        stamp, overloads = pickle.loads(stream.read())
        return overloads if stamp == self._source_stamp else {}

    def _load_data(self, name):
        raw = verified_bytes(self._data_path(name))
        if raw is None:
            raise OSError(name)  # IndexDataCacheFile.load reads an OSError as a miss
        return pickle.loads(raw)

    def save(self, key, data):
        raise AssertionError("the shipped kernels are never written")


class _NoFile:
    """The user tier where no folder is writable: nothing found, nothing kept."""

    def load(self, key):
        return None

    def save(self, key, data):
        pass


class KernelCache(FunctionCache):
    """numba's function cache with the shipped kernels in front: ``load_overload`` looks there first, then in the
    user tier (numba's own locators and files: the folder :mod:`marine_formation._jit` chose); ``save_overload``
    writes the user tier only. With ``user_tier=False`` (no writable folder) only the shipped kernels are used.
    ``on_miss``: called when neither tier has the kernel (numba compiles it next)."""

    def __init__(self, py_func, user_tier: bool = True, on_miss=None):  # numba's Cache.__init__, with two tiers
        self._on_miss = on_miss
        self._name = repr(py_func)
        self._py_func = py_func
        self._impl = _ShippedImpl(py_func)
        locator = self._impl.locator
        self._shipped = _ShippedFile(locator.get_cache_path(), self._impl.filename_base,
                                     (locator.get_source_stamp(), sources_fingerprint()))
        self._user_impl = self._cache_file = None
        if user_tier:
            try:
                self._user_impl = CompileResultCacheImpl(py_func)
            except RuntimeError:  # no writable locator for this file
                self._user_impl = None
        if self._user_impl is not None:
            user = self._user_impl.locator
            self._cache_path = user.get_cache_path()
            self._cache_file = IndexDataCacheFile(self._cache_path, self._user_impl.filename_base,
                                                  (user.get_source_stamp(), sources_fingerprint()))
        else:
            self._cache_path = locator.get_cache_path()
            self._cache_file = _NoFile()
        self.enable()

    def _load_overload(self, sig, target_context):
        if not self._enabled:
            return None
        key = self._index_key(sig, target_context.codegen())
        data = self._shipped.load(key) if manifest() is not None else None
        if data is None:
            data = self._cache_file.load(key)
        if data is None:  # numba compiles it next
            if self._on_miss is not None:
                self._on_miss()
            return None
        return self._impl.rebuild(target_context, data)

    def _save_overload(self, sig, data):
        if not self._enabled or self._user_impl is None or not self._impl.check_cachable(data):
            return
        self._user_impl.locator.ensure_cache_path()
        key = self._index_key(sig, data.codegen)
        self._cache_file.save(key, self._impl.reduce(data))
