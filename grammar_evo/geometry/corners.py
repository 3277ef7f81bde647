"""Which coarse boundary vertices go on the corners of a boundary curve (the supports).

Each corner takes its closest coarse vertex of the outer loop. When two corners share their
closest vertex — the drawn positions of a design after strip deletions are only rough, and a
few coarse vertices can crowd one side — the corners take instead the distinct vertices, in
order along the loop, of least total squared distance to them: any coarse boundary vertex can
carry a support, so such a design is not rejected for its drawing. Only a loop with fewer
coarse vertices than the curve has corners cannot be supported as the problem asks.
"""

from __future__ import annotations

import numpy as np

from grammar_evo.errors import GeometryError


def assign_corners(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Return, for each corner, the index into ``points`` of the vertex put on it.

    Parameters
    ----------
    points : ndarray, shape (n, 2)
        Plan positions of the coarse vertices of the outer loop, counter-clockwise.
    corners : ndarray, shape (k, 2)
        The curve's corner points, counter-clockwise.

    Raises
    ------
    GeometryError
        If the loop has fewer coarse vertices than there are corners.

    Examples
    --------
    >>> square = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    >>> loop = np.array([(0.1, 0.0), (0.9, 0.0), (0.5, 0.95), (0.2, 0.5)])
    >>> assign_corners(loop, square).tolist()   # (0.5, 0.95) is closest to both top corners
    [0, 1, 2, 3]
    """
    n, k = len(points), len(corners)
    if n < k:
        raise GeometryError(
            f"the outer boundary has {n} coarse vertices for the {k} corners "
            "of the boundary curve: fewer vertices than supports"
        )
    dist = np.sum((points[None, :, :] - corners[:, None, :]) ** 2, axis=2)  # (k, n)
    nearest = dist.argmin(axis=1)
    if np.unique(nearest).size == k:
        return nearest
    return _ordered_matching(dist)


def _ordered_matching(dist: np.ndarray) -> np.ndarray:
    """Distinct vertices in cyclic order minimising the total of ``dist`` (k corners × n
    vertices): for each vertex of the first corner, a dynamic programme over the rest."""
    k, n = dist.shape
    best, choice = np.inf, None
    for start in range(n):
        order = (start + np.arange(n)) % n
        d = dist[:, order]
        # cost[i, j]: corners 0..i placed, corner i on order[j]; corner 0 on order[0]
        cost = np.full((k, n), np.inf)
        back = np.zeros((k, n), dtype=np.int64)
        cost[0, 0] = d[0, 0]
        for i in range(1, k):
            prefix = np.minimum.accumulate(cost[i - 1])
            arg = _running_argmin(cost[i - 1])
            cost[i, 1:] = prefix[:-1] + d[i, 1:]
            back[i, 1:] = arg[:-1]
        j = int(np.argmin(cost[k - 1]))
        if cost[k - 1, j] < best:
            picks = [j]
            for i in range(k - 1, 0, -1):
                picks.append(int(back[i, picks[-1]]))
            best, choice = cost[k - 1, j], order[np.array(picks[::-1])]
    return choice


def _running_argmin(values: np.ndarray) -> np.ndarray:
    """Index of the minimum of ``values[: j + 1]`` for each ``j`` (the first of equals)."""
    out = np.zeros(values.size, dtype=np.int64)
    for j in range(1, values.size):
        out[j] = j if values[j] < values[out[j - 1]] else out[j - 1]
    return out
