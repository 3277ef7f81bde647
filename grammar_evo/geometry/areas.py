"""Face areas and tributary (lumped) areas of dense meshes, vectorised over all faces.

Faces are ``(F, 4)`` arrays with triangles padded as ``(a, b, c, c)``: the vector area of a
quad, half the cross product of its diagonals, is then exact for triangles too.
"""

from __future__ import annotations

import numpy as np


def signed_plan_areas(xy: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Signed plan areas (F,) of the faces (positive counter-clockwise), from x and y."""
    x, y = xy[:, 0], xy[:, 1]
    f0, f1, f2, f3 = faces[:, 0], faces[:, 1], faces[:, 2], faces[:, 3]
    return 0.5 * ((x[f2] - x[f0]) * (y[f3] - y[f1]) - (y[f2] - y[f0]) * (x[f3] - x[f1]))


def vector_areas(xyz: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Vector areas (F, 3): half the cross product of the diagonals (exact for planar faces
    and triangles; for a warped quad, the area of its projection on the best plane through
    the diagonals)."""
    return np.column_stack(_half_cross(xyz, faces))


def face_areas(xyz: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Face areas (F,): the norms of the vector areas."""
    ax, ay, az = _half_cross(xyz, faces)
    return np.sqrt(ax * ax + ay * ay + az * az)


def _half_cross(xyz: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, ...]:
    # by coordinate columns: gathering (F, 4, 3) corner blocks and numpy's cross product cost
    # several times as much on the few hundred faces of a dense mesh
    xyz = np.asarray(xyz, dtype=float)
    f0, f1, f2, f3 = faces[:, 0], faces[:, 1], faces[:, 2], faces[:, 3]
    d1 = [xyz[f2, k] - xyz[f0, k] for k in range(3)]
    d2 = [xyz[f3, k] - xyz[f1, k] for k in range(3)]
    return (
        0.5 * (d1[1] * d2[2] - d1[2] * d2[1]),
        0.5 * (d1[2] * d2[0] - d1[0] * d2[2]),
        0.5 * (d1[0] * d2[1] - d1[1] * d2[0]),
    )


def tributary_areas(xyz: np.ndarray, faces: np.ndarray, projected: bool = False) -> np.ndarray:
    """Lumped area (n,) of each vertex: its barycentric share of the faces around it.

    The share of corner ``v`` of a face is the region bounded by ``v``, the midpoints of its
    two edges and the face centroid (the corners of a parallelogram get a quarter each, of a
    triangle a third each). With ``projected`` the plan (xy) areas are lumped, otherwise the
    3D areas; the shares of a face add up to its (planar) area, so the lumped areas add up to
    the mesh area.
    """
    p = np.asarray(xyz, dtype=float)[faces]
    if projected:
        p = p.copy()
        p[..., 2] = 0.0
    tri = faces[:, 2] == faces[:, 3]
    count = np.where(tri, 3.0, 4.0)
    centroid = (p.sum(axis=1) - np.where(tri[:, None], p[:, 3], 0.0)) / count[:, None]
    nxt = np.roll(p, -1, axis=1)
    prv = np.roll(p, 1, axis=1)
    # a triangle (a, b, c, c) has corners a, b, c at positions 0, 1, 2; its previous corner
    # of a is c (position 3 = 2), and corner 2's next is c itself: fix it to a
    nxt[tri, 2] = p[tri, 0]
    m_next = 0.5 * (p + nxt)
    m_prev = 0.5 * (p + prv)
    c = centroid[:, None, :]
    # the kite (v, m_next, c, m_prev) as the cross product of its diagonals
    kite = 0.5 * np.cross(c - p, m_prev - m_next)
    share = np.linalg.norm(kite, axis=2)
    share[tri, 3] = 0.0
    return np.bincount(faces.reshape(-1), weights=share.reshape(-1), minlength=len(xyz))
