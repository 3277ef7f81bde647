"""Anderson mixing: a faster route to the fixed point of a slowly contracting map.

Given the last few iterates ``z_i`` and their map values ``g_i = G(z_i)``, the next iterate
is the combination of the ``g_i`` whose residuals ``f_i = g_i - z_i`` combine to the
smallest one (Walker and Ni 2011, the "type II" form). The fixed point is that of ``G``; only
the path to it changes.
"""

from __future__ import annotations

import numpy as np

from grammar_evo.geometry import _relax_kernels as kernels

_NONE = np.zeros(0)


class AndersonMixer:
    """Mix the last ``depth`` + 1 iterates of a fixed-point iteration (0: no mixing)."""

    def __init__(self, depth: int):
        self.depth = depth
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # the last (f, g)
        # differences of consecutive residuals f_i and map values g_i, as a ring of rows
        # (compiled, see _relax_kernels.anderson_mix), and their inner products
        self._df = self._dg = _NONE.reshape(0, 0)
        self._gram = np.zeros((depth, depth))
        self._count = self._head = 0

    def reset(self) -> None:
        """Forget the history (after a step that went astray)."""
        self._last = None
        self._count = self._head = 0

    def mix(self, z: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Return the next iterate from the current one ``z`` and its map value ``g`` (``g``
        itself while there is no history, or where the mix is not finite, which also forgets
        the history)."""
        if self.depth == 0:
            return g
        z, g = np.ascontiguousarray(z, dtype=float), np.ascontiguousarray(g, dtype=float)
        if self._df.shape[1] != g.size:
            self._df, self._dg = np.empty((2, self.depth, g.size))
            self.reset()
        # the last map value is read when the differences are taken, at the next call: a
        # caller that clips the returned g in place clips the history's too
        last_f, last_g = (_NONE, _NONE) if self._last is None else self._last
        f, mixed, self._count, self._head = kernels.anderson_mix(
            z, g, last_f, last_g, self._df, self._dg, self._gram, self._count, self._head
        )
        self._last = f, g
        if mixed.size == g.size:
            return mixed
        if self._count:
            self.reset()
        return g
