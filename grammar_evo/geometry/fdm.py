"""The Force Density Method (Schek 1974) on the edges of a dense mesh.

With force densities ``q_e = f_e / l_e`` fixed, the equilibrium of every free vertex,
``Σ_e q_e (x_w - x_v) + p_v = 0`` over its edges ``e = (v, w)``, is linear: with ``C`` the
edge-vertex incidence matrix and ``D = Cᵀ diag(q) C``, the free positions solve
``D_ff x_f = p_f - D_fx x_x`` for x, y and z at once (one factorisation, three right-hand
sides). Positive force densities are tension: a net hanging from its fixed vertices under
downward loads, or, under upward loads, the inverted compression shell standing on them (the
form and the force magnitudes are the same).

The load path is ``LP = Σ_e |f_e| l_e = Σ_e |q_e| l_e²``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grammar_evo.errors import GeometryError
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.linalg.cholesky import BandedPattern, SingularMatrixError
from grammar_evo.linalg.connectivity import unheld_part


@dataclass(frozen=True, eq=False)
class FDMResult:
    """Outcome of :func:`force_density`.

    Attributes
    ----------
    mesh : DenseMesh
        The form-found mesh (fixed vertices unmoved).
    forces : ndarray, shape (E,)
        Axial force ``q_e l_e`` of every edge of ``mesh.edges`` (positive in tension).
    lengths : ndarray, shape (E,)
    residuals : ndarray, shape (n, 3)
        ``p_v + Σ_e q_e (x_w - x_v)``: zero at free vertices up to rounding, minus the
        reaction at fixed ones.
    load_path : float
        ``Σ_e |f_e| l_e``.
    """

    mesh: DenseMesh
    forces: np.ndarray
    lengths: np.ndarray
    residuals: np.ndarray
    load_path: float


def force_density(
    mesh: DenseMesh, fixed: np.ndarray, q: float | np.ndarray, loads: np.ndarray
) -> FDMResult:
    """Return the equilibrium of ``mesh`` with vertices ``fixed`` held, force densities ``q``
    on its edges and nodal ``loads``.

    Parameters
    ----------
    mesh : DenseMesh
        Its positions are the fixed vertices' positions (free ones are solved for).
    fixed : array_like of int or bool
        Indices or a boolean mask of the fixed vertices.
    q : float or ndarray, shape (E,)
        Positive force density of every edge (in the order of ``mesh.edges``).
    loads : ndarray, shape (n, 3)
        Nodal forces.

    Raises
    ------
    ValueError
        If a force density is not positive and finite or an array has the wrong shape.
    GeometryError
        If the equations are singular: a connected part of free vertices is joined to no
        fixed vertex (the message names one of its vertices), or, failing that, a pivot of
        the factorisation vanishes (the message names its vertex).
    """
    n = mesh.n_vertices
    edges = mesh.edges
    q = np.broadcast_to(np.asarray(q, dtype=float), (edges.shape[0],))
    bad = np.flatnonzero(~(np.isfinite(q) & (q > 0)))
    if bad.size:
        raise ValueError(
            f"edge {bad[0]} {edges[bad[0]].tolist()} has force density "
            f"{q[bad[0]]}: force densities must be positive"
        )
    loads = np.asarray(loads, dtype=float)
    if loads.shape != (n, 3):
        raise ValueError(f"loads must have shape ({n}, 3), got {loads.shape}")
    fixed = np.asarray(fixed)
    if fixed.dtype == bool:
        if fixed.shape != (n,):
            raise ValueError(f"a fixed mask must have shape ({n},), got {fixed.shape}")
        mask = fixed.copy()
    else:
        mask = np.zeros(n, dtype=bool)
        mask[fixed.astype(np.int64).reshape(-1)] = True
    free = np.flatnonzero(~mask)
    xyz = mesh.vertices.copy()
    u, v = edges[:, 0], edges[:, 1]
    if free.size:
        # with every q > 0, D_ff is positive definite exactly when each connected part of
        # the mesh holds a fixed vertex; otherwise the part floats (D_ff has a kernel)
        loose = unheld_part(n, edges, mask)
        if loose.size:
            size = "1 vertex" if loose.size == 1 else f"{loose.size} vertices"
            raise GeometryError(
                f"force density equations are singular: free vertex "
                f"{loose[0]} is in a connected part of {size} joined to no "
                f"fixed vertex"
            )
        index = np.full(n, -1, dtype=np.int64)
        index[free] = np.arange(free.size)
        rows = np.concatenate([u, v, u, v])
        cols = np.concatenate([u, v, v, u])
        values = np.concatenate([q, q, -q, -q])
        keep = (index[rows] >= 0) & (index[cols] >= 0)
        order = mesh.vertex_order
        order = index[order[index[order] >= 0]]
        pattern = BandedPattern(free.size, index[rows[keep]], index[cols[keep]], order=order)
        try:
            factor = pattern.factorise(values[keep])
        except SingularMatrixError as err:
            raise GeometryError(
                f"force density equations are singular at free vertex {free[err.index]} ({err})"
            ) from err
        # the fixed vertices' pull on the free ones moves to the right-hand side
        coupled = (index[rows] >= 0) & (index[cols] < 0)
        rhs = np.take(loads, free, 0)
        pull = values[coupled][:, None] * np.take(xyz, cols[coupled], 0)
        for k in range(3):
            rhs[:, k] -= np.bincount(index[rows[coupled]], pull[:, k], free.size)
        xyz[free] = factor.solve(rhs)
    vec = np.take(xyz, v, 0) - np.take(xyz, u, 0)
    lengths = np.sqrt(np.einsum("ij,ij->i", vec, vec))
    pull = q[:, None] * vec
    residuals = loads.copy()
    for k in range(3):
        residuals[:, k] += np.bincount(u, pull[:, k], n) - np.bincount(v, pull[:, k], n)
    forces = q * lengths
    return FDMResult(
        mesh=mesh.with_vertices(xyz),
        forces=forces,
        lengths=lengths,
        residuals=residuals,
        load_path=float(np.sum(np.abs(forces) * lengths)),
    )
