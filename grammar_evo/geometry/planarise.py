"""Planarisation of the quads of a dense mesh by alternating projections.

Each iteration projects every quad, independently, onto its least-squares plane (through its
vertex centroid, normal to the direction of least variance of its four vertices), then merges
the copies of each vertex at their mean. Triangles are planar and take no part; fixed vertices
stay put. The iteration stops when no quad vertex lies farther than the tolerance from its
face's plane, or when the budget is spent.

The plane fits are batched: the smallest eigenpair of every quad's 3 × 3 scatter matrix is
computed in closed form (the trigonometric solution of the characteristic cubic, then the
eigenvector as the largest cross product of two rows of ``M - λI``), as LAPACK's batched
``eigh`` is an order of magnitude slower on hundreds of tiny matrices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grammar_evo.geometry.dense import DenseMesh


@dataclass(frozen=True)
class PlanariseConfig:
    """Parameters of :func:`planarise`.

    Attributes
    ----------
    iterations : int
        Budget of projection-merge iterations.
    tolerance : float
        Stop when every quad vertex is within ``tolerance`` (length units) of its face's
        least-squares plane.
    fix_boundary : bool
        Keep the boundary vertices (the supports) where they are.
    """

    iterations: int = 100
    tolerance: float = 1e-4
    fix_boundary: bool = True

    def __post_init__(self) -> None:
        if self.iterations < 0 or int(self.iterations) != self.iterations:
            raise ValueError(f"iterations must be a non-negative integer, got {self.iterations}")
        if not self.tolerance >= 0:
            raise ValueError(f"tolerance must be non-negative, got {self.tolerance}")


@dataclass(frozen=True, eq=False)
class PlanariseResult:
    """Outcome of :func:`planarise`.

    Attributes
    ----------
    mesh : DenseMesh
        The planarised mesh.
    iterations : int
        Projection-merge iterations run.
    planarity : float
        Largest distance of a quad vertex to its face's least-squares plane at the end.
    converged : bool
        Whether ``planarity <= tolerance``.
    deviation : float
        Mean distance moved by the vertices (all of them, fixed ones moving 0).
    """

    mesh: DenseMesh
    iterations: int
    planarity: float
    converged: bool
    deviation: float


def smallest_eigenvectors(sxx: np.ndarray, sxy: np.ndarray, sxz: np.ndarray, syy: np.ndarray,
                          syz: np.ndarray, szz: np.ndarray) -> tuple[np.ndarray, ...]:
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
    for other in ((sxy * f - sxz * syz, sxz * sxz - a * f, a * syz - sxy * sxz),
                  (d * f - syz * syz, syz * sxz - sxy * f, sxy * syz - d * sxz)):
        norm = other[0] ** 2 + other[1] ** 2 + other[2] ** 2
        take = norm > best_norm
        best = tuple(np.where(take, o, b) for o, b in zip(other, best, strict=True))
        best_norm = np.where(take, norm, best_norm)
    scale = np.maximum(np.maximum(np.abs(sxx), np.abs(syy)), np.abs(szz)) + np.abs(sxy) \
        + np.abs(sxz) + np.abs(syz)
    # a repeated smallest eigenvalue leaves every cross product at rounding level
    degenerate = best_norm <= (1e-12 * scale * scale) ** 2
    inv = 1.0 / np.sqrt(np.where(degenerate, 1.0, best_norm))
    return (np.where(degenerate, 0.0, best[0] * inv), np.where(degenerate, 0.0, best[1] * inv),
            np.where(degenerate, 1.0, best[2] * inv))


def _fit(px: np.ndarray, py: np.ndarray, pz: np.ndarray) -> tuple[np.ndarray, ...]:
    """Centred coordinates (4, k) and unit normals of the least-squares planes of the
    quadruples whose coordinates are the columns of ``px, py, pz`` (4, k)."""
    dx, dy, dz = px - 0.25 * _sum4(px), py - 0.25 * _sum4(py), pz - 0.25 * _sum4(pz)
    nx, ny, nz = smallest_eigenvectors(_sum4(dx * dx), _sum4(dx * dy), _sum4(dx * dz),
                                       _sum4(dy * dy), _sum4(dy * dz), _sum4(dz * dz))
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


def planarise(mesh: DenseMesh, config: PlanariseConfig = PlanariseConfig(),
              fixed: np.ndarray | None = None) -> PlanariseResult:
    """Return ``mesh`` with its quads made planar by alternating projections.

    Parameters
    ----------
    mesh : DenseMesh
    config : PlanariseConfig
    fixed : ndarray of bool, shape (n,), optional
        Vertices that must not move; by default the boundary if ``config.fix_boundary``.
    """
    n = mesh.n_vertices
    if fixed is None:
        fixed = mesh.boundary_mask if config.fix_boundary else np.zeros(n, dtype=bool)
    quads = np.ascontiguousarray(mesh.faces[~mesh.is_triangle].T)  # (4, k)
    flat = quads.reshape(-1)
    count = np.bincount(flat, minlength=n).astype(float)
    moving = (count > 0) & ~np.asarray(fixed, dtype=bool)
    inv_count = 1.0 / np.where(moving, count, 1.0)
    start = mesh.vertices
    coords = [np.ascontiguousarray(start[:, k]) for k in range(3)]
    done, planarity = 0, 0.0
    while True:
        p = [np.take(c, quads) for c in coords]
        dx, dy, dz, nx, ny, nz = _fit(*p)
        offset = dx * nx + dy * ny + dz * nz
        planarity = float(np.abs(offset).max(initial=0.0))
        if planarity <= config.tolerance or done >= config.iterations:
            break
        done += 1
        for k, normal in enumerate((nx, ny, nz)):
            merged = np.bincount(flat, (p[k] - offset * normal).reshape(-1), n) * inv_count
            coords[k] = np.where(moving, merged, coords[k])
    xyz = np.column_stack(coords)
    move = np.linalg.norm(xyz - start, axis=1)
    return PlanariseResult(mesh=mesh.with_vertices(xyz), iterations=done, planarity=planarity,
                           converged=planarity <= config.tolerance,
                           deviation=float(move.mean()) if n else 0.0)
