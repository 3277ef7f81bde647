"""Placing the inner boundary loops (holes) of a dense mesh, each on its own curve.

A mesh with holes has one outer loop (placed by :func:`~grammar_evo.geometry.boundary.
place_boundary`) and inner loops; the problem states a closed curve for each hole (the input
meshes' own inner outlines, say). :func:`match_holes` pairs each inner loop with the curve
nearest it, and :func:`place_hole` puts the loop on its curve the way the outer one is put on
its own: the coarse vertices at their closest curve points, the dense ones evenly spaced in arc
length between, and a vertex held on each corner of the curve, so that no face has to wrap a
corner (a face that does folds or turns concave there in the relaxation).

The corners of a hole are held by coarse vertices, as the outer corners are: the distinct
ones, in order, nearest the corners (:func:`~grammar_evo.geometry.corners.assign_corners`).
A loop with fewer coarse vertices than its curve has corners cannot be placed: a strip
deletion that collapses one edge of a square courtyard leaves three coarse vertices, and one
coarse face then has to wrap a corner of the courtyard. Smoothing cannot lay such a face out
(tried with the corner held by the dense vertex nearest it: no such design became valid, of
the British Museum ones at 60, 200 and 500 faces nor of the courtyard example's; they fold,
or keep concave quads), so the design is invalid with that reason before it is relaxed, as
one with too few outer coarse vertices for the outer corners is.

What holding the corners does not cure by itself: a convex corner of a courtyard (a reflex
corner of the roof, 270°) held by a coarse vertex of two faces (180° in the pattern). Any
weighted Laplacian smoothing pulls the vertices next to it into the courtyard: the harmonic
extension of a boundary map linear along both sides of a 270° corner maps the pattern's
bisector there onto the bisector of the excluded quadrant. Equal weights, no quad diagonals,
no Anderson mixing, a Tutte start: most such British Museum designs still folded. So where
the smoothing's fixed point of a mesh with holes folds, :func:`~grammar_evo.geometry.relax.
relax` untangles it (:mod:`grammar_evo.geometry.untangle`): a barrier energy of the face
corners, which cannot pass through a fold, minimised from that fixed point with every loop
still sliding on its own curve and the corners still held. On the 300 sampled genomes of the
courtyard example, the British Museum meshes and their poles version, every design that kept
its corners and folded came out fold-free.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from grammar_evo.errors import GeometryError
from grammar_evo.geometry.boundary import place_knots
from grammar_evo.geometry.corners import assign_corners
from grammar_evo.geometry.curves import BoundaryCurve
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.mesh.embedding import largest_loop

_CENTRE_SAMPLES = 64


@dataclass(frozen=True, eq=False)
class LoopPlacement:
    """A boundary loop placed on its curve.

    Attributes
    ----------
    curve : BoundaryCurve
    loop : ndarray of int
        The loop's dense vertices, counter-clockwise in plan, starting at a corner vertex
        (or a coarse one).
    params : ndarray
        Unwrapped increasing arc-length parameters of the ``loop`` vertices.
    corners : ndarray of int
        Dense vertices put on the curve corners, in the curve's corner order.
    """

    curve: BoundaryCurve
    loop: np.ndarray
    params: np.ndarray
    corners: np.ndarray


def inner_loops(mesh: DenseMesh) -> list[np.ndarray]:
    """The boundary loops other than the outer one, each counter-clockwise in plan.

    The orientation comes from the topology, not the drawing (a hole drawn folded after strip
    deletions still runs the right way): in face orientation the outer loop and the holes
    run opposite ways.
    """
    loops = mesh.boundary_loops
    if len(loops) < 2:
        return []
    best, area = largest_loop(mesh.vertices, loops)
    return [loop[::-1].copy() if area > 0 else loop for i, loop in enumerate(loops) if i != best]


def _centre(curve: BoundaryCurve) -> np.ndarray:
    return curve.point(np.linspace(0.0, curve.length, _CENTRE_SAMPLES, endpoint=False)).mean(0)


def match_holes(
    mesh: DenseMesh, holes: Sequence[BoundaryCurve]
) -> list[tuple[np.ndarray, BoundaryCurve]]:
    """Pair each inner loop of ``mesh`` (see :func:`inner_loops`) with a hole curve: the
    pairing of least total distance between the loops' and the curves' centres.

    Raises
    ------
    GeometryError
        If the mesh has another number of inner loops than there are hole curves.
    """
    loops = inner_loops(mesh)
    if len(loops) != len(holes):
        raise GeometryError(
            f"the mesh has {len(loops)} inner boundaries, the plan {len(holes)} holes"
        )
    if not loops:
        return []
    centres = np.array([mesh.vertices[loop, :2].mean(axis=0) for loop in loops])
    targets = np.array([_centre(h) for h in holes])
    rows, cols = linear_sum_assignment(
        np.linalg.norm(centres[:, None, :] - targets[None, :, :], axis=2)
    )
    return [(loops[int(r)], holes[int(c)]) for r, c in zip(rows, cols, strict=True)]


def place_hole(mesh: DenseMesh, loop: np.ndarray, curve: BoundaryCurve) -> LoopPlacement:
    """Place the counter-clockwise inner ``loop`` on ``curve``, a vertex on each corner.

    Raises
    ------
    GeometryError
        If the loop has no coarse vertex, fewer vertices than the curve has corners, or its
        coarse vertices are not in order along the curve or land on one point.
    """
    coarse = np.flatnonzero(np.isin(loop, mesh.coarse_vertices))
    if coarse.size == 0:
        raise GeometryError("an inner boundary has no coarse vertex to place on its curve")
    corners = curve.corners
    if coarse.size < corners.size:
        x, y = mesh.vertices[loop, :2].mean(axis=0)
        raise GeometryError(
            f"the inner boundary about ({x:.3g}, {y:.3g}) has {coarse.size} coarse vertices "
            f"for the {corners.size} corners of its curve: fewer vertices than supports (a "
            "coarse face would wrap a corner)"
        )
    corner_pos = assign_corners(mesh.vertices[loop[coarse], :2], curve.point(corners))
    loop, params, corner_ids = place_knots(mesh, loop, coarse, corner_pos, curve)
    return LoopPlacement(curve, loop, params, corner_ids)
