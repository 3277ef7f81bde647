"""Vectorised 3D beam element matrices: Euler–Bernoulli, or Timoshenko with shear areas.

Every function works on all ``m`` elements at once and returns stacked arrays. Element DOFs
are ordered ``[ux, uy, uz, rx, ry, rz]`` at the start node, then the same at the end node.

Local axes: ``x`` runs from the start node to the end node. Local ``z`` is the global Z axis
made orthogonal to ``x`` (so it points "up" for every non-vertical bar); for a vertical bar
(``x`` within ``VERTICAL_TOL`` of ±Z) global X takes its place. Local ``y = z × x`` completes
a right-handed triad. ``Iz`` governs bending in the local x-y plane, ``Iy`` in the x-z plane.
"""

from __future__ import annotations

import numpy as np

from grammar_evo.mechanics._frame_kernels import rotate_blocks

VERTICAL_TOL = 1e-6
"""A bar is vertical when the horizontal part of its unit axis is shorter than this (below
it, orthogonalising global Z would amplify rounding in the local z axis)."""


def local_axes(start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Element lengths and rotation matrices.

    Parameters
    ----------
    start, end : ndarray, shape (m, 3)
        Coordinates of the start and end nodes.

    Returns
    -------
    length : ndarray, shape (m,)
    rotation : ndarray, shape (m, 3, 3)
        Rows are the local x, y, z unit vectors in global coordinates, so that
        ``local = rotation @ global``.
    """
    axis = end - start
    length = np.linalg.norm(axis, axis=1)
    x = axis / length[:, None]
    vertical = np.hypot(x[:, 0], x[:, 1]) < VERTICAL_TOL
    reference = np.zeros_like(x)
    reference[:, 2] = ~vertical
    reference[:, 0] = vertical
    z = reference - np.sum(reference * x, axis=1)[:, None] * x
    z /= np.linalg.norm(z, axis=1)[:, None]
    y = np.cross(z, x)
    return length, np.stack([x, y, z], axis=1)


TERM_NAMES = ("axial", "torsion", "xy12", "xy6", "xy4", "xy2", "xz12", "xz6", "xz4", "xz2")
"""The ten distinct entries of a local beam matrix (see :func:`element_matrices`)."""


def element_matrices(terms: np.ndarray) -> np.ndarray:
    """Local 12 × 12 beam matrices, shape (m, 12, 12), from their ten terms (m, 10).

    The terms ``(a, t, z12, z6, z4, z2, y12, y6, y4, y2)`` (:data:`TERM_NAMES`) are the axial
    ``±a`` and torsional ``±t`` couplings and the four bending terms of the local x-y plane
    (uy with rz) and of the x-z plane (uz with ry, opposite sign coupling); the elastic and the
    geometric stiffness share this pattern.
    """
    a, t, z12, z6, z4, z2, y12, y6, y4, y2 = np.moveaxis(np.asarray(terms, dtype=float), 1, 0)
    values = {
        (0, 0): a,
        (6, 6): a,
        (0, 6): -a,
        (3, 3): t,
        (9, 9): t,
        (3, 9): -t,
        (1, 1): z12,
        (7, 7): z12,
        (1, 7): -z12,
        (1, 5): z6,
        (1, 11): z6,
        (5, 7): -z6,
        (7, 11): -z6,
        (5, 5): z4,
        (11, 11): z4,
        (5, 11): z2,
        (2, 2): y12,
        (8, 8): y12,
        (2, 8): -y12,
        (2, 4): -y6,
        (2, 10): -y6,
        (4, 8): y6,
        (8, 10): y6,
        (4, 4): y4,
        (10, 10): y4,
        (4, 10): y2,
    }
    k = np.zeros((a.shape[0], 12, 12))
    for (i, j), v in values.items():
        k[:, i, j] = v
        k[:, j, i] = v
    return k


def _bending(
    EI: np.ndarray, L: np.ndarray, phi: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The four bending stiffness terms of one plane, with shear parameter ``phi`` (0: none)."""
    c = EI / (1.0 + phi)
    return 12 * c / L**3, 6 * c / L**2, (4 + phi) * c / L, (2 - phi) * c / L


def stiffness_terms(
    E: np.ndarray,
    G: np.ndarray,
    A: np.ndarray,
    Iy: np.ndarray,
    Iz: np.ndarray,
    J: np.ndarray,
    length: np.ndarray,
    Asy: np.ndarray | None = None,
    Asz: np.ndarray | None = None,
) -> np.ndarray:
    """The terms (m, 10) of :func:`local_stiffness` (see :func:`element_matrices`)."""
    L = length
    phi_y = 0.0 if Asy is None else 12 * E * Iz / (G * Asy * L**2)
    phi_z = 0.0 if Asz is None else 12 * E * Iy / (G * Asz * L**2)
    return np.column_stack(
        [E * A / L, G * J / L, *_bending(E * Iz, L, phi_y), *_bending(E * Iy, L, phi_z)]
    )


def local_stiffness(
    E: np.ndarray,
    G: np.ndarray,
    A: np.ndarray,
    Iy: np.ndarray,
    Iz: np.ndarray,
    J: np.ndarray,
    length: np.ndarray,
    Asy: np.ndarray | None = None,
    Asz: np.ndarray | None = None,
) -> np.ndarray:
    """Local elastic stiffness matrices, shape (m, 12, 12), of prismatic beams.

    Euler–Bernoulli without shear areas. With the shear areas ``Asy`` (shear along local y,
    bending in the x-y plane) and ``Asz`` (along z, the x-z plane) the beams are Timoshenko's:
    the exact stiffness of a prismatic beam with shear deformation, through the shear
    parameters ``Φy = 12 E Iz / (G Asy L²)`` and ``Φz = 12 E Iy / (G Asz L²)``.
    """
    return element_matrices(stiffness_terms(E, G, A, Iy, Iz, J, length, Asy, Asz))


def geometric_terms(
    A: np.ndarray, Iy: np.ndarray, Iz: np.ndarray, length: np.ndarray
) -> np.ndarray:
    """The terms (m, 10) of :func:`local_geometric_stiffness` (see :func:`element_matrices`)."""
    L = length
    inv = 1.0 / L
    bending = [1.2 * inv, 0.1 * np.ones_like(L), 2.0 * L / 15.0, -L / 30.0]
    return np.column_stack([inv, (Iy + Iz) / A * inv, *bending, *bending])


def local_geometric_stiffness(
    A: np.ndarray, Iy: np.ndarray, Iz: np.ndarray, length: np.ndarray
) -> np.ndarray:
    """Local consistent geometric stiffness per unit axial force, shape (m, 12, 12).

    Multiplied by the axial force ``N`` (tension positive) this is the matrix PyNite's P-Delta
    analysis uses: the cubic-Hermite bending terms ``N/L·[6/5, L/10, 2L²/15, −L²/30]`` in both
    planes, an axial term ``N/L·[1, −1]`` and a torsional term ``N/L·(Iy + Iz)/A·[1, −1]``.
    """
    return element_matrices(geometric_terms(A, Iy, Iz, length))


def to_global(k_local: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Rotate stacked local 12×12 matrices to global axes: ``Tᵀ k T``, ``T = diag(R, R, R, R)``.

    Returns a new array of shape (m, 12, 12).
    """
    out = np.empty(np.shape(k_local))
    rotate_blocks(
        np.ascontiguousarray(k_local, dtype=float), np.ascontiguousarray(rotation, dtype=float), out
    )
    return out
