"""Per-env standard normals, drawn in blocks: the one random-number helper of the simulator and the sensors.

Row ``i`` comes only from ``rngs[i]`` and is drawn at the same step counts whatever
the batch size, so an env alone and the same env in a batch see the same numbers.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

_BLOCK_NUMBERS = 4096  # normals per env per refill: few Python calls, bounded memory for large batches


class NoiseBlocks:
    """``take()`` returns the next ``shape`` normals of every env, ``(n_envs,) + shape``."""

    def __init__(self, n_envs: int, shape: tuple[int, ...]):
        self.shape = tuple(int(s) for s in shape)
        size = int(np.prod(self.shape, dtype=np.int64))
        self.block = max(1, _BLOCK_NUMBERS // max(size, 1))
        # (block, n_envs, ...): the numbers of one draw for every env are contiguous, so the in-step take is a
        # C-contiguous view and the kernels see one array layout whatever the path (no second compile)
        self._buf = np.zeros((self.block, n_envs) + self.shape)
        self._pos = np.full(n_envs, self.block)
        self._rows = np.arange(n_envs)
        self._zeros = np.zeros((n_envs,) + self.shape)
        self._common: int | None = None  # the position of every env when they are in step

    def reset(self, envs) -> None:
        """Discard the drawn-ahead numbers of ``envs`` (their generators were replaced or reseeded)."""
        if self._common is not None:
            self._pos[:] = self._common
        self._pos[envs] = self.block
        self._common = None

    def take(self, rngs: Sequence[np.random.Generator], envs: np.ndarray | None = None) -> np.ndarray:
        """The next normals of each env in ``envs`` (default all); other rows are zero and keep their place."""
        if envs is None and self._common is not None and self._common < self.block:
            out = self._buf[self._common]  # every env at the same place: a view, no gather
            self._common += 1
            return out
        pos = self._pos
        if self._common is not None:  # leave the in-step mode: every env's place is the common one
            pos[:] = self._common
        self._common = None
        rows = self._rows if envs is None else np.asarray(envs, dtype=np.int64)
        for i in rows[pos[rows] >= self.block]:
            self._buf[:, i] = rngs[i].standard_normal((self.block,) + self.shape)
            pos[i] = 0
        if envs is None:
            out = self._buf[pos, rows]
        else:
            out = self._zeros.copy()
            out[rows] = self._buf[pos[rows], rows]
        pos[rows] += 1
        if envs is None and pos.min() == pos.max():
            self._common = int(pos[0])
        return out
