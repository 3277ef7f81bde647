"""Linear and second-order static analysis of 3D rigid-jointed Euler–Bernoulli frames.

Units are SI throughout: m, N, N·m, Pa. DOFs per node are ``(ux, uy, uz, rx, ry, rz)`` in
global axes; the element local axes are documented in :mod:`grammar_evo.mechanics.elements`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from grammar_evo.errors import AnalysisError, FrameModelError
from grammar_evo.linalg.cholesky import BandedCholesky, SingularMatrixError
from grammar_evo.linalg.connectivity import unheld_part
from grammar_evo.linalg.node_blocks import factorise_node_blocks
from grammar_evo.linalg.ordering import BorderedOrder, bordered_order
from grammar_evo.mechanics.elements import (
    element_matrices,
    geometric_terms,
    local_axes,
    stiffness_terms,
    to_global,
)
from grammar_evo.mechanics.model import (
    DOF_NAMES,
    FrameModel,
    point_load,
    support_mask,
    surface_load,
)
from grammar_evo.mechanics.second_order import ElementOperators, solve_second_order

__all__ = [
    "DOF_NAMES",
    "AnalysisError",
    "Assembly",
    "FrameModel",
    "FrameModelError",
    "FrameResult",
    "StiffnessFactor",
    "analyse",
    "assemble",
    "factorise",
    "point_load",
    "support_mask",
    "surface_load",
]

_LINEAR_RESIDUAL_TOL = 1e-6


@dataclass(frozen=True, eq=False)
class Assembly:
    """Global element matrices and DOF bookkeeping of a model.

    Attributes
    ----------
    model : FrameModel
    free : ndarray of bool, shape (6n,)
        Free global DOFs; reduced DOF ``i`` is global DOF ``flatnonzero(free)[i]``.
    element_dofs : ndarray of int, shape (m, 12)
        Global DOF indices of each element.
    element_reduced : ndarray of int, shape (m, 12)
        Reduced DOF indices of each element, −1 where the DOF is fixed.
    element_stiffness : ndarray, shape (m, 12, 12)
        Elastic stiffness of each element in global axes.
    stiffness_terms : ndarray, shape (m, 10)
        The terms of each element's local elastic stiffness
        (:func:`grammar_evo.mechanics.elements.stiffness_terms`).
    lengths : ndarray, shape (m,)
    rotations : ndarray, shape (m, 3, 3)
        Local axes, see :func:`grammar_evo.mechanics.elements.local_axes`.
    """

    model: FrameModel
    free: np.ndarray
    element_dofs: np.ndarray
    element_reduced: np.ndarray
    element_stiffness: np.ndarray
    stiffness_terms: np.ndarray
    lengths: np.ndarray
    rotations: np.ndarray

    @property
    def n_free(self) -> int:
        return int(np.count_nonzero(self.free))

    @cached_property
    def stiffness(self) -> sp.csc_matrix:
        """Reduced linear stiffness (free DOFs only), assembled COO → CSC.

        The solver scatters the element matrices straight into the banded factor instead; this
        matrix is for inspection and for comparing factorisations.
        """
        m = self.model.n_elements
        rows = np.broadcast_to(self.element_reduced[:, :, None], (m, 12, 12))
        cols = np.broadcast_to(self.element_reduced[:, None, :], (m, 12, 12))
        keep = (rows >= 0) & (cols >= 0)
        return sp.coo_matrix(
            (self.element_stiffness[keep], (rows[keep], cols[keep])),
            shape=(self.n_free, self.n_free),
        ).tocsc()


def assemble(model: FrameModel) -> Assembly:
    """Element stiffness matrices in global axes and the free-DOF numbering."""
    m = model.n_elements
    start, end = model.nodes[model.elements[:, 0]], model.nodes[model.elements[:, 1]]
    lengths, rotations = local_axes(start, end)
    terms = stiffness_terms(
        model.E, model.G, model.A, model.Iy, model.Iz, model.J, lengths, model.Asy, model.Asz
    )
    dofs = (6 * model.elements[:, :, None] + np.arange(6)).reshape(m, 12)
    free = ~model.supports.reshape(-1)
    reduced = np.full(free.size, -1)
    reduced[free] = np.arange(np.count_nonzero(free))
    arrays = dict(
        free=free,
        element_dofs=dofs,
        element_reduced=reduced[dofs],
        element_stiffness=to_global(element_matrices(terms), rotations),
        stiffness_terms=terms,
        lengths=lengths,
        rotations=rotations,
    )
    for array in arrays.values():
        array.setflags(write=False)
    return Assembly(model=model, **arrays)


@dataclass(frozen=True, eq=False)
class StiffnessFactor:
    """The factorised reduced linear stiffness.

    Attributes
    ----------
    factor : BandedCholesky
        Over all ``6n`` DOFs, node ``i``'s DOF ``r`` being unknown ``6i + r``, the fixed DOFs
        as unit rows (see :func:`grammar_evo.linalg.node_blocks.factorise_node_blocks`).
    free : ndarray of bool, shape (6n,)
    """

    factor: BandedCholesky
    free: np.ndarray

    @property
    def bandwidth(self) -> int:
        return self.factor.bandwidth

    @property
    def n_border(self) -> int:
        """DOFs (free or not) of the border nodes."""
        return self.factor.n_border

    @cached_property
    def scale(self) -> np.ndarray:
        """``1/sqrt(diag K)`` per reduced DOF."""
        return self.factor.scale[self.free]

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Return ``K⁻¹ rhs`` for reduced vectors, shape (n_free,) or (n_free, k)."""
        rhs = np.asarray(rhs, dtype=float)
        full = np.zeros((self.free.size, *rhs.shape[1:]))
        full[self.free] = rhs
        return self.factor.solve(full)[self.free]

    def half_solve(self, rhs: np.ndarray) -> np.ndarray:
        """Return the forward half of :meth:`solve` for a block (n_free, k), whose columns'
        squared norms are ``rhsᵀ K⁻¹ rhs`` (see :meth:`BandedCholesky.half_solve`)."""
        full = np.zeros((self.free.size, rhs.shape[1]))
        full[self.free] = rhs
        return self.factor.half_solve(full)

    def back_solve(self, half: np.ndarray) -> np.ndarray:
        """Return ``K⁻¹ rhs`` (n_free, k) from ``half = half_solve(rhs)``."""
        return self.factor.back_solve(half)[self.free]


def factorise(assembly: Assembly, nodes: BorderedOrder | None = None) -> StiffnessFactor:
    """Factorise the reduced linear stiffness (RCM order + bordered-band Cholesky).

    ``nodes`` is the node elimination order, by default
    :func:`grammar_evo.linalg.ordering.bordered_order` of the bars.

    Raises
    ------
    AnalysisError
        ``"mechanism: ..."`` naming a node of a connected part of the frame that has no
        support, or else the node and DOF where positive definiteness was lost (for a
        rigid-body mode, the last DOF of the mode in elimination order).
    """
    model = assembly.model
    # a part with no support moves as a rigid body: find it in the graph, not by rounding
    loose = unheld_part(model.n_nodes, model.elements, model.supports.any(axis=1))
    if loose.size:
        size = "1 node" if loose.size == 1 else f"{loose.size} nodes"
        raise AnalysisError(
            f"mechanism: stiffness matrix is singular: the part of the frame "
            f"with node {loose[0]} ({size}) has no support"
        )
    if nodes is None:
        nodes = bordered_order(model.n_nodes, model.elements)
    try:
        factor = factorise_node_blocks(
            assembly.element_stiffness,
            model.elements,
            np.concatenate([nodes.band, nodes.border]),
            nodes.border.size,
            ~assembly.free,
        )
    except SingularMatrixError as exc:
        node, dof = divmod(exc.index, 6)
        raise AnalysisError(
            f"mechanism: stiffness matrix is singular ({exc} at node {node} {DOF_NAMES[dof]})"
        ) from exc
    return StiffnessFactor(factor, assembly.free)


@dataclass(frozen=True, eq=False)
class FrameResult:
    """Results of :func:`analyse` for ``k`` load cases.

    Attributes
    ----------
    displacements : ndarray, shape (k, n, 6)
        Nodal displacements (m) and rotations (rad) in global axes.
    axial_forces : ndarray, shape (k, m)
        Bar axial forces in N, tension positive: ``EA·ε`` (``ε`` the elongation over the
        length) in first order, the self-consistent ``EA·ε/(1 − ε)`` in second order (see
        :func:`analyse`).
    strain_energy : ndarray, shape (k,)
        ``W = ½ fᵀu`` in J, with the (second-order, if requested) displacements.
    iterations : ndarray of int, shape (k,)
        Back-substitutions with the factorised linear stiffness spent on the second-order
        iteration (0 for a first-order analysis).
    converged : ndarray of bool, shape (k,)
        False if the second-order iteration reached ``max_iter`` without converging.
    """

    displacements: np.ndarray
    axial_forces: np.ndarray
    strain_energy: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray


def _load_cases(model: FrameModel, loads: np.ndarray) -> np.ndarray:
    f = np.asarray(loads, dtype=float)
    if f.ndim == 2:
        f = f[None]
    if f.ndim != 3 or f.shape[1:] != (model.n_nodes, 6):
        raise FrameModelError(f"loads must have shape (k, {model.n_nodes}, 6), got {f.shape}")
    bad = np.argwhere(~np.isfinite(f))
    if bad.size:
        case, node, dof = bad[0]
        raise FrameModelError(f"load case {case}: non-finite load at node {node} {DOF_NAMES[dof]}")
    return f.reshape(f.shape[0], -1)


def _operators(assembly: Assembly, second_order: bool) -> ElementOperators:
    model = assembly.model
    geometric = None
    if second_order:
        geometric = geometric_terms(model.A, model.Iy, model.Iz, assembly.lengths)
    return ElementOperators(
        assembly.element_reduced,
        assembly.n_free,
        assembly.rotations,
        assembly.stiffness_terms,
        geometric,
        assembly.lengths,
        model.E * model.A,
    )


def _check_linear(
    ops: ElementOperators, chol: StiffnessFactor, rhs: np.ndarray, u: np.ndarray
) -> None:
    # A rigid-body mode can survive the pivot test only as huge, inaccurate displacements,
    # which the unit-scaled residual exposes.
    error = np.linalg.norm(chol.scale[:, None] * (rhs - ops.stiffness(u)), axis=0)
    reference = np.linalg.norm(chol.scale[:, None] * rhs, axis=0)
    if not np.isfinite(u).all() or np.any(error > _LINEAR_RESIDUAL_TOL * reference):
        raise AnalysisError(
            "mechanism: stiffness matrix is singular (linear solve residual too large)"
        )


def analyse(
    model: FrameModel,
    loads: np.ndarray,
    second_order: bool = False,
    tol: float = 1e-8,
    max_iter: int = 50,
    *,
    update_axial: bool = True,
    node_order: BorderedOrder | None = None,
) -> FrameResult:
    """Static analysis of all load cases with one factorisation of the linear stiffness.

    Parameters
    ----------
    model : FrameModel
    loads : ndarray, shape (k, n, 6) or (n, 6)
        Nodal forces (N) and moments (N·m) in global axes; loads on fixed DOFs go straight
        into the supports.
    second_order : bool
        Include the geometric stiffness ``Kg(N)`` of the bar axial forces (P-Delta).
    tol : float
        Second-order convergence: ``‖f − (K + Kg(N(u))) u‖_{K⁻¹} <= tol · ‖f‖_{K⁻¹}``.
    max_iter : int
        Cap on back-substitutions in the second-order iteration (per load case); reaching it
        returns ``converged=False`` rather than hanging.
    update_axial : bool
        If True (default), ``N`` follows ``u`` to convergence, like Karamba3D's second-order
        analysis. If False, ``N`` is the first-order axial force and ``(K + Kg(N_lin)) u = f``
        is solved, which is what PyNite's ``analyze_PDelta`` computes (one step with ``Kg``
        of the first-order axial forces).
    node_order : BorderedOrder, optional
        Node elimination order (see :func:`factorise`), for a caller that already has one
        for this graph, e.g. :attr:`grammar_evo.geometry.DenseMesh.edge_order`.

    Returns
    -------
    FrameResult

    Raises
    ------
    FrameModelError
        Malformed loads.
    AnalysisError
        A mechanism (singular stiffness), buckling (``K + Kg(N)`` not positive definite) or a
        non-finite second-order residual.

    Notes
    -----
    ``Kg`` is the consistent (cubic Hermite) beam geometric stiffness of PyNite's
    ``Member3D.kg``, including its axial ``N/L`` and torsional ``N·(Iy+Iz)/(A·L)`` terms (tension
    positive, stiffening). PyNite evaluates it at ``N = EA·ε`` of the first-order solution
    (``update_axial=False`` here). With ``update_axial`` the axial force is the one the element
    transmits, ``(EA + N)·ε = N``, i.e. ``N = EA·ε/(1 − ε)``; ``EA·ε`` would overstate a
    column's compression by ``P/EA``, an error that the second-order amplification multiplies.

    The linear factorisation is the only one: the iteration is conjugate gradients on
    ``K + Kg(N)`` preconditioned by it, with restarts when ``N`` is updated (see
    :mod:`grammar_evo.mechanics.second_order`). A non-positive curvature in CG proves the load
    is above the buckling load; it is found when the load excites the buckling mode, which a
    perfectly symmetric load on a symmetric structure may not.
    """
    f = _load_cases(model, loads)
    n_cases = f.shape[0]
    asm = assemble(model)
    u = np.zeros_like(f)
    iterations = np.zeros(n_cases, dtype=np.int64)
    converged = np.ones(n_cases, dtype=bool)
    ops = _operators(asm, second_order)
    if ops.n_free:
        chol = factorise(asm, node_order)
        rhs = f[:, asm.free].T
        u_red = chol.solve(rhs)
        _check_linear(ops, chol, rhs, u_red)
        if second_order:
            for c in range(n_cases):
                u_red[:, c], iterations[c], converged[c] = solve_second_order(
                    ops, chol, rhs[:, c], u_red[:, c], tol, max_iter, update_axial, c
                )
        u[:, asm.free] = u_red.T
    u_local = np.moveaxis(u[:, asm.element_dofs], 0, -1)
    axial_forces = ops.axial_forces(u_local, geometric=second_order).T
    energy = 0.5 * np.sum(f * u, axis=1)
    for array in (u, axial_forces, energy, iterations, converged):
        array.setflags(write=False)
    return FrameResult(
        displacements=u.reshape(n_cases, model.n_nodes, 6),
        axial_forces=axial_forces,
        strain_energy=energy,
        iterations=iterations,
        converged=converged,
    )
