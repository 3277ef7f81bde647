"""Compiled per-face loops of the panel metrics (:mod:`grammar_evo.geometry.metrics`).

A few hundred faces: one loop over them costs less than the two dozen numpy calls over (F, 4,
3) corner blocks it replaces. Faces are (F, 4) int64 rows, a triangle ``(a, b, c, c)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def face_curvatures(xyz, faces):
    """Return the curvature ``2 dL / (L1 + L2)`` (F,) of every face (0 for triangles); ``dL``
    is the distance between the lines of the diagonals, or between the parallel lines where
    the diagonals are parallel (a degenerate quad)."""
    out = np.empty(faces.shape[0])
    for f in range(faces.shape[0]):
        c0, c1, c2, c3 = faces[f, 0], faces[f, 1], faces[f, 2], faces[f, 3]
        if c2 == c3:
            out[f] = 0.0
            continue
        d1x, d1y, d1z = xyz[c2, 0] - xyz[c0, 0], xyz[c2, 1] - xyz[c0, 1], xyz[c2, 2] - xyz[c0, 2]
        d2x, d2y, d2z = xyz[c3, 0] - xyz[c1, 0], xyz[c3, 1] - xyz[c1, 1], xyz[c3, 2] - xyz[c1, 2]
        ox, oy, oz = xyz[c1, 0] - xyz[c0, 0], xyz[c1, 1] - xyz[c0, 1], xyz[c1, 2] - xyz[c0, 2]
        nx, ny, nz = d1y * d2z - d1z * d2y, d1z * d2x - d1x * d2z, d1x * d2y - d1y * d2x
        n_len = np.sqrt(nx * nx + ny * ny + nz * nz)
        l1 = np.sqrt(d1x * d1x + d1y * d1y + d1z * d1z)
        l2 = np.sqrt(d2x * d2x + d2y * d2y + d2z * d2z)
        if n_len <= 1e-12 * l1 * l2:
            ax, ay, az = oy * d1z - oz * d1y, oz * d1x - ox * d1z, ox * d1y - oy * d1x
            dl = np.sqrt(ax * ax + ay * ay + az * az) / (l1 if l1 > 0 else 1.0)
        else:
            dl = abs(ox * nx + oy * ny + oz * nz) / n_len
        total = l1 + l2
        out[f] = 2.0 * dl / (total if total > 0 else 1.0)
    return out


@njit(cache=True)
def corner_angles(xyz, faces):
    """Return the corner angles in degrees (F, 4) between consecutive edges, NaN in a
    triangle's unused fourth slot, and the equiangle skewness (F,) of every face: against
    90° for quads, 60° for triangles."""
    n_faces = faces.shape[0]
    angles = np.empty((n_faces, 4))
    skew = np.empty(n_faces)
    for f in range(n_faces):
        triangle = faces[f, 2] == faces[f, 3]
        corners = 3 if triangle else 4
        low, high = np.inf, -np.inf
        for j in range(corners):
            here, after = faces[f, j], faces[f, (j + 1) % corners]
            before = faces[f, (j + 3) % 4]  # a triangle's first corner follows its last, c
            ux, uy, uz = (
                xyz[before, 0] - xyz[here, 0],
                xyz[before, 1] - xyz[here, 1],
                xyz[before, 2] - xyz[here, 2],
            )
            vx, vy, vz = (
                xyz[after, 0] - xyz[here, 0],
                xyz[after, 1] - xyz[here, 1],
                xyz[after, 2] - xyz[here, 2],
            )
            cx, cy, cz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
            cross = np.sqrt(cx * cx + cy * cy + cz * cz)
            angle = np.arctan2(cross, ux * vx + uy * vy + uz * vz) * (180.0 / np.pi)
            angles[f, j] = angle
            low, high = min(low, angle), max(high, angle)
        if triangle:
            angles[f, 3] = np.nan
        ideal = 60.0 if triangle else 90.0
        skew[f] = max((high - ideal) / (180.0 - ideal), (ideal - low) / ideal)
    return angles, skew
