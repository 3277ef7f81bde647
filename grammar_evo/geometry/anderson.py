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
        self._f: list[np.ndarray] = []
        self._g: list[np.ndarray] = []

    def reset(self) -> None:
        """Forget the history (after a step that went astray)."""
        self._f.clear()
        self._g.clear()

    def mix(self, z: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Return the next iterate from the current one ``z`` and its map value ``g``."""
        if self.depth == 0:
            return g
        self._f.append(g - z)
        self._g.append(g)
        if len(self._f) > self.depth + 1:
            del self._f[0], self._g[0]
        if len(self._f) < 2:
            return g
        f = np.array(self._f)
        df = f[1:] - f[:-1]
        # least squares min |f_k - dfᵀ γ| by its (tiny, regularised) normal equations
        gram = df @ df.T
        gram.flat[:: gram.shape[0] + 1] += 1e-12 * np.trace(gram) + 1e-300
        gamma = np.linalg.solve(gram, df @ f[-1])
        gs = np.array(self._g)
        mixed = g - gamma @ (gs[1:] - gs[:-1])
        if not np.isfinite(mixed).all():
            self.reset()
            return g
        return mixed
