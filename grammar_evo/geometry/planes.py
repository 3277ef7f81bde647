"""Least-squares planes of point quadruples, and the warp of quads.

The warp of a quad is the largest distance of its vertices to its least-squares plane (through
its vertex centroid, normal to the direction of least variance). The plane fits are batched:
the smallest eigenpair of every quad's 3 × 3 scatter matrix is computed in closed form (the
trigonometric solution of the characteristic cubic, then the eigenvector as the largest cross
product of two rows of ``M - λI``), as LAPACK's batched ``eigh`` is an order of magnitude
slower on hundreds of tiny matrices.
"""

from __future__ import annotations

import numpy as np


def smallest_eigenvectors(
    sxx: np.ndarray,
    sxy: np.ndarray,
    sxz: np.ndarray,
    syy: np.ndarray,
    syz: np.ndarray,
    szz: np.ndarray,
) -> tuple[np.ndarray, ...]:
    """Unit eigenvectors ``(x, y, z)`` of the smallest eigenvalues of symmetric 3 × 3 matrices
    given by their six distinct entries (arrays of one shape).

    Where the two smallest eigenvalues coincide the direction is not unique: the result is
    then ``(0, 0, 1)``.
    """
    mean = (sxx + syy + szz) / 3.0
    a, d, f = sxx - mean, syy - mean, szz - mean
    p = np.sqrt((a * a + d * d + f * f + 2.0 * (sxy * sxy + sxz * sxz + syz * syz)) / 6.0)
    det = a * (d * f - syz * syz) - sxy * (sxy * f - syz * sxz) + sxz * (sxy * syz - d * sxz)
    safe = np.where(p > 0, p, 1.0)
    r = np.clip(det / (2.0 * safe * safe * safe), -1.0, 1.0)
    smallest = mean + 2.0 * p * np.cos(np.arccos(r) / 3.0 + 2.0 * np.pi / 3.0)
    a, d, f = sxx - smallest, syy - smallest, szz - smallest
    # the rows of M - λI are (a, sxy, sxz), (sxy, d, syz), (sxz, syz, f): their pairwise
    # cross products are parallel to the eigenvector; the largest is the most accurate
    best = (sxy * syz - sxz * d, sxz * sxy - a * syz, a * d - sxy * sxy)
    best_norm = best[0] ** 2 + best[1] ** 2 + best[2] ** 2
    for other in (
        (sxy * f - sxz * syz, sxz * sxz - a * f, a * syz - sxy * sxz),
        (d * f - syz * syz, syz * sxz - sxy * f, sxy * syz - d * sxz),
    ):
        norm = other[0] ** 2 + other[1] ** 2 + other[2] ** 2
        take = norm > best_norm
        best = tuple(np.where(take, o, b) for o, b in zip(other, best, strict=True))
        best_norm = np.where(take, norm, best_norm)
    scale = (
        np.maximum(np.maximum(np.abs(sxx), np.abs(syy)), np.abs(szz))
        + np.abs(sxy)
        + np.abs(sxz)
        + np.abs(syz)
    )
    # a repeated smallest eigenvalue leaves every cross product at rounding level
    degenerate = best_norm <= (1e-12 * scale * scale) ** 2
    inv = 1.0 / np.sqrt(np.where(degenerate, 1.0, best_norm))
    return (
        np.where(degenerate, 0.0, best[0] * inv),
        np.where(degenerate, 0.0, best[1] * inv),
        np.where(degenerate, 1.0, best[2] * inv),
    )


def _fit(px: np.ndarray, py: np.ndarray, pz: np.ndarray) -> tuple[np.ndarray, ...]:
    """Centred coordinates (4, k) and unit normals of the least-squares planes of the
    quadruples whose coordinates are the columns of ``px, py, pz`` (4, k)."""
    dx, dy, dz = px - 0.25 * _sum4(px), py - 0.25 * _sum4(py), pz - 0.25 * _sum4(pz)
    nx, ny, nz = smallest_eigenvectors(
        _sum4(dx * dx),
        _sum4(dx * dy),
        _sum4(dx * dz),
        _sum4(dy * dy),
        _sum4(dy * dz),
        _sum4(dz * dz),
    )
    return dx, dy, dz, nx, ny, nz


def _sum4(a: np.ndarray) -> np.ndarray:
    # explicit row sums: numpy's reduction over a short leading axis is several times slower
    return a[0] + a[1] + a[2] + a[3]


def quad_planes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares planes of point quadruples (k, 4, 3): centroids (k, 3) and unit normals
    (k, 3), the directions of least variance."""
    p = np.asarray(points, dtype=float)
    _, _, _, nx, ny, nz = _fit(p[:, :, 0].T, p[:, :, 1].T, p[:, :, 2].T)
    return p.mean(axis=1), np.column_stack([nx, ny, nz])


def quad_warps(xyz: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Warp (k,) of each quad ``quads`` (k, 4): the largest distance of its vertices to its
    least-squares plane."""
    xyz = np.asarray(xyz, dtype=float)
    q = np.ascontiguousarray(np.asarray(quads).T)
    dx, dy, dz, nx, ny, nz = _fit(xyz[q, 0], xyz[q, 1], xyz[q, 2])
    return np.abs(dx * nx + dy * ny + dz * nz).max(axis=0, initial=0.0)
