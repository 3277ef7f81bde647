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


# the cofactors of a symmetric 3 × 3 matrix, flattened row-major: C_ij = M_a M_b - M_c M_d,
# for (i, j) in (00, 01, 02, 11, 12, 22), then the full adjugate from those six
_COFACTOR = np.array([(4, 8, 5, 5), (2, 5, 1, 8), (1, 5, 2, 4), (0, 8, 2, 2), (1, 2, 0, 5),
                      (0, 4, 1, 1)]).T
_ADJUGATE = np.array([0, 1, 2, 1, 3, 4, 2, 4, 5])


def _power_step(m: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """One power-iteration step with the adjugates of symmetric matrices ``m`` (3, 3, k) from
    unit vectors ``normal`` (3, k): the smallest eigenvalue's eigenvector is the adjugate's
    dominant one, so a good guess improves by the ratio of the two smallest eigenvalues."""
    a, b, c, d = np.take(m.reshape(9, -1), _COFACTOR, axis=0)  # each (6, k)
    adjugate = np.take(a * b - c * d, _ADJUGATE, axis=0).reshape(3, 3, -1)
    v = np.einsum("ijk,jk->ik", adjugate, normal)
    size = np.sqrt(np.einsum("ik,ik->k", v, v))
    # collinear or coincident points (a rank-1 or zero scatter) keep their previous normal
    keep = size <= 1e-300
    return np.where(keep, normal, v / np.where(keep, 1.0, size))


def planarise(mesh: DenseMesh, config: PlanariseConfig = PlanariseConfig(),
              fixed: np.ndarray | None = None) -> PlanariseResult:
    """Return ``mesh`` with its quads made planar by alternating projections.

    The planes of the first iteration are fitted exactly (closed form); each later iteration
    refines the previous normals by one adjugate power step, which converges to the exact
    least-squares normal by the ratio of the two smallest eigenvalues of the quad's scatter
    matrix (below 1e-4 for the nearly flat panels of a dense mesh).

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
    count = np.bincount(quads.reshape(-1), minlength=n).astype(float)
    moving = (count > 0) & ~np.asarray(fixed, dtype=bool)
    inv_count = 1.0 / np.where(moving, count, 1.0)
    # one bincount merges all three coordinates: coordinate c of vertex v goes to c n + v
    slots = (quads[None] + n * np.arange(3)[:, None, None]).reshape(-1)
    start = mesh.vertices
    xyz = np.ascontiguousarray(start.T)  # (3, n)
    done, planarity, normal = 0, 0.0, None
    while True:
        p = np.take(xyz, quads, axis=1)  # (3, 4, k)
        d = p - 0.25 * (p[:, 0] + p[:, 1] + p[:, 2] + p[:, 3])[:, None]
        scatter = np.einsum("ipk,jpk->ijk", d, d)
        if normal is None:
            normal = np.stack(smallest_eigenvectors(scatter[0, 0], scatter[0, 1],
                                                    scatter[0, 2], scatter[1, 1],
                                                    scatter[1, 2], scatter[2, 2]))
        else:
            normal = _power_step(scatter, normal)
        offset = np.einsum("ipk,ik->pk", d, normal)
        planarity = float(np.abs(offset).max(initial=0.0))
        if planarity <= config.tolerance or done >= config.iterations:
            break
        done += 1
        projected = p - offset[None] * normal[:, None]
        merged = np.bincount(slots, projected.reshape(-1), 3 * n).reshape(3, n) * inv_count
        xyz = np.where(moving, merged, xyz)
    xyz = np.ascontiguousarray(xyz.T)
    move = np.linalg.norm(xyz - start, axis=1)
    return PlanariseResult(mesh=mesh.with_vertices(xyz), iterations=done, planarity=planarity,
                           converged=planarity <= config.tolerance,
                           deviation=float(move.mean()) if n else 0.0)
