"""Anderson mixing: a faster route to the fixed point of a slowly contracting map.

Given the last few iterates ``z_i`` and their map values ``g_i = G(z_i)``, the next iterate
is the combination of the ``g_i`` whose residuals ``f_i = g_i - z_i`` combine to the
smallest one (Walker and Ni 2011, the "type II" form). The fixed point is that of ``G``; only
the path to it changes.
"""

from __future__ import annotations

import numpy as np


class AndersonMixer:
    """Mix the last ``depth`` + 1 iterates of a fixed-point iteration (0: no mixing)."""

    def __init__(self, depth: int):
        self.depth = depth
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # the last (f, g)
        self._df: list[np.ndarray] = []  # differences of consecutive residuals f_i
        self._dg: list[np.ndarray] = []  # and of the map values g_i

    def reset(self) -> None:
        """Forget the history (after a step that went astray)."""
        self._last = None
        self._df.clear()
        self._dg.clear()

    def mix(self, z: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Return the next iterate from the current one ``z`` and its map value ``g``."""
        if self.depth == 0:
            return g
        f = g - z
        # the differences kept as they come: the history is not restacked and subtracted
        # at every call
        if self._last is not None:
            self._df.append(f - self._last[0])
            self._dg.append(g - self._last[1])
            if len(self._df) > self.depth:
                del self._df[0], self._dg[0]
        self._last = f, g
        if not self._df:
            return g
        df = np.array(self._df)
        # least squares min |f_k - dfᵀ γ| by its (tiny, regularised) normal equations
        gram = df @ df.T
        gram.flat[:: gram.shape[0] + 1] += 1e-12 * np.trace(gram) + 1e-300
        gamma = np.linalg.solve(gram, df @ f)
        mixed = g - gamma @ np.array(self._dg)
        if not np.isfinite(mixed).all():
            self.reset()
            return g
        return mixed
