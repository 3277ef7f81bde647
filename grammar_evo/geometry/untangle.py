"""Untangling a folded plan mesh: the fold-free minimiser of a barrier energy of its corners,
each boundary loop sliding on its curve.

Area-weighted Laplacian smoothing cannot lay out every mesh with holes without folding: a
coarse vertex of two faces held on a convex corner of a courtyard (a reflex, 270° corner of
the roof) makes its harmonic extension send the edge between the two faces into the
courtyard (see :mod:`grammar_evo.geometry.holes`), and no weighting of a linear smoothing
cures that. An energy that grows without bound as a corner flattens does: it cannot pass
through a fold, so its minimiser reached from a fold-free point stays fold-free.

The energy sums, over the corners of the faces (the triangle of a corner vertex and its two
neighbours in the face; the one triangle of a triangular face), a function of the Jacobian
``J`` of the map from a reference corner (a square's, or an equilateral triangle's, of the
mean face size) onto the corner:

    f(J) = (1 - θ) |J|² / χ(det J) + θ (det² J + 1) / χ(det J),
    χ(D) = (D + sqrt(ε² + D²)) / 2,

the first term the conformal distortion (least for a square corner), the second the size
(least at the mean size; θ = 1/128, so shape comes first). For ε > 0 it is finite whatever
the fold; as ε → 0 it becomes a barrier at ``det J = 0``. Minimising it with ε lowered after
each round by the rule of Garanzha et al., *Foldover-free maps in 50 lines of code* (2021),
untangles a folded start; once no corner is flat or reversed, ε drops to a negligible value
and the result is a minimiser of the barrier energy: every corner turning the right way, so
every quad convex. The corners of boundary vertices of a single face are left out: their
angle is the curve's there (180° on a straight side), whatever the pattern.

Each round is solved by Newton's method: the free vertices move in plan, the sliding ones
along their curves (the curve replaced by its tangent in the Hessian), each corner's Hessian
made positive semi-definite by clipping its eigenvalues, steps halved until the energy falls.
Nothing in it is random: the same start gives the same result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

THETA = 1.0 / 128.0
"""Weight of the size term against the conformal one."""

TINY = 1e-10
"""The ε of the last rounds: the energy's barrier, in units of the reference corner's det."""

SIGMA = 0.3
"""Least fraction by which a round lowers χ of the flattest corner (Garanzha et al. take 0.1;
0.3 needs a third of the rounds on the courtyard designs, with the same outcome)."""

ROUND_STEPS, STEPS = 10, 100
"""Newton steps per round while ε is not negligible (the next round goes on from there), and
in the last rounds."""

_SQUARE = np.eye(2)
_EQUILATERAL = np.linalg.inv(np.array([[1.0, 0.5], [0.0, np.sqrt(3.0) / 2.0]]))
"""Inverses of the reference corners (columns: the edges to the next and previous vertex)."""

_DET_HESSIAN = np.array([[0, 0, 0, 1], [0, 0, -1, 0], [0, -1, 0, 0], [1, 0, 0, 0]], float)
"""Second derivatives of det J in (J00, J01, J10, J11)."""


@dataclass(frozen=True, eq=False)
class Corners:
    """Corner triangles: corner vertex, next and previous vertex in the face, the inverse of
    the reference corner (of unit size) and the reference area."""

    centre: np.ndarray
    after: np.ndarray
    before: np.ndarray
    inverse: np.ndarray
    weight: np.ndarray


def corners_of(faces: np.ndarray, is_triangle: np.ndarray, boundary: np.ndarray) -> Corners:
    """Return the four corners of each quad and one of each triangle ``(a, b, c, c)``, less
    those whose angle no layout can make convex: the corners of a boundary vertex of one face
    (the curve's angle there) and of an interior vertex of two faces (180° each); ``boundary``
    is the vertices' boundary mask."""
    quads, tris = faces[~is_triangle], faces[is_triangle]
    centre = np.concatenate([quads.reshape(-1), tris[:, 0]])
    after = np.concatenate([np.roll(quads, -1, axis=1).reshape(-1), tris[:, 1]])
    before = np.concatenate([np.roll(quads, 1, axis=1).reshape(-1), tris[:, 2]])
    nq, nt = quads.size, len(tris)
    inverse = np.concatenate(
        [np.broadcast_to(_SQUARE, (nq, 2, 2)), np.broadcast_to(_EQUILATERAL, (nt, 2, 2))]
    )
    # a quad's four corner triangles cover it twice; a triangle's one covers it once
    weight = np.concatenate([np.full(nq, 0.5), np.full(nt, np.sqrt(3.0) / 4.0)])
    faces_at = np.bincount(np.concatenate([quads.reshape(-1), tris[:, :3].reshape(-1)]))
    count = faces_at[centre]
    keep = np.where(boundary[centre], count > 1, count > 2)
    return Corners(centre[keep], after[keep], before[keep], inverse[keep], weight[keep])


def _chi(d: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """χ(d), χ'(d), χ''(d), without the cancellation of ``d + sqrt(ε² + d²)`` for d << 0."""
    root = np.sqrt(eps * eps + d * d)
    chi = np.where(d > 0, 0.5 * (d + root), 0.5 * eps * eps / (root - np.minimum(d, 0.0)))
    return chi, 0.5 * (1.0 + d / root), 0.5 * eps * eps / root**3


def jacobians(xy: np.ndarray, c: Corners, size: float) -> np.ndarray:
    """Jacobians (m, 2, 2) of the reference corners (of side ``size``) onto the corners."""
    edges = np.stack([xy[c.after] - xy[c.centre], xy[c.before] - xy[c.centre]], axis=2)
    return edges @ c.inverse / size


def determinants(xy: np.ndarray, c: Corners, size: float) -> np.ndarray:
    """det J of each corner (negative: the corner is reversed)."""
    jac = jacobians(xy, c, size)
    return jac[:, 0, 0] * jac[:, 1, 1] - jac[:, 0, 1] * jac[:, 1, 0]


def corner_energy(jac: np.ndarray, eps: float, hessian: bool):
    """Energies (m,), gradients (m, 4) and, if ``hessian``, Hessians (m, 4, 4) of the corner
    function ``f`` (see the module) in ``vec J``."""
    j = jac.reshape(-1, 4)
    det = j[:, 0] * j[:, 3] - j[:, 1] * j[:, 2]
    norm2 = np.sum(j * j, axis=1)
    chi, d1, d2 = _chi(det, eps)
    u, u1 = 1.0 / chi, -d1 / chi**2
    size_term = det * det + 1.0
    value = ((1.0 - THETA) * norm2 + THETA * size_term) * u
    cof = np.column_stack([j[:, 3], -j[:, 2], -j[:, 1], j[:, 0]])
    a = 2.0 * (1.0 - THETA) * u
    b = (1.0 - THETA) * norm2 * u1 + THETA * (2.0 * det * u + size_term * u1)
    grad = a[:, None] * j + b[:, None] * cof
    if not hessian:
        return value, grad, None
    u2 = -d2 / chi**2 + 2.0 * d1 * d1 / chi**3
    c = (1.0 - THETA) * norm2 * u2 + THETA * (2.0 * u + 4.0 * det * u1 + size_term * u2)
    mixed = np.einsum("mi,mj->mij", j, cof)
    h = (
        a[:, None, None] * np.eye(4)
        + (2.0 * (1.0 - THETA) * u1)[:, None, None] * (mixed + np.transpose(mixed, (0, 2, 1)))
        + c[:, None, None] * np.einsum("mi,mj->mij", cof, cof)
        + b[:, None, None] * _DET_HESSIAN
    )
    return value, grad, h


def convexified(h: np.ndarray) -> np.ndarray:
    """The Hessians (m, 4, 4) with their negative eigenvalues set to zero."""
    w, v = np.linalg.eigh(h)
    return np.einsum("mij,mj,mkj->mik", v, np.maximum(w, 0.0), v)


class Untangler:
    """The corner energy of a mesh as a function of its unknowns: the plan coordinates of
    the ``free`` vertices, then the curve parameters of the ``sliding`` ones (on ``curves``,
    an object with ``point(s)`` and ``tangent(s)``); every other vertex stays at ``xy``."""

    def __init__(self, xy, free, sliding, curves, corners: Corners, size: float):
        self.xy, self.free, self.sliding = xy, free, sliding
        self.curves, self.corners, self.size = curves, corners, size
        self.nf = free.size
        n = len(xy)
        self.index = np.full((n, 2), -1, dtype=np.int64)
        self.index[free] = 2 * np.arange(self.nf)[:, None] + np.arange(2)
        self.index[sliding] = 2 * self.nf + np.arange(sliding.size)[:, None]
        self.n = 2 * self.nf + sliding.size
        # the local coordinates of a corner: (after, before, centre) x (x, y); J[i, k] has
        # the derivative (role[r] @ M)[k] / size in coordinate i of vertex r
        self.local = np.stack([corners.after, corners.before, corners.centre], axis=1)
        role = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])
        coef = np.einsum("rl,mlk->mrk", role, corners.inverse) / size
        self.basis = np.zeros((len(coef), 2, 2, 3, 2))  # (m, i, k, r, i')
        for i in range(2):
            self.basis[:, i, :, :, i] = np.transpose(coef, (0, 2, 1))
        self.basis = self.basis.reshape(-1, 4, 6)

    def points(self, z: np.ndarray) -> np.ndarray:
        """Plan points (n, 2) of every vertex at the unknowns ``z``."""
        out = self.xy.copy()
        out[self.free] = z[: 2 * self.nf].reshape(-1, 2)
        out[self.sliding] = self.curves.point(z[2 * self.nf :])
        return out

    def _scale(self, z: np.ndarray) -> np.ndarray:
        """d(coordinate)/d(unknown) (n, 2): 1 for free vertices, the tangent for sliding."""
        scale = np.zeros_like(self.xy)
        scale[self.free] = 1.0
        scale[self.sliding] = self.curves.tangent(z[2 * self.nf :])
        return scale

    def energy(self, z: np.ndarray, eps: float) -> float:
        """The energy at ``z`` (infinite where a corner is reversed and ε is negligible)."""
        value, _, _ = corner_energy(jacobians(self.points(z), self.corners, self.size), eps, False)
        total = float(np.sum(value * self.corners.weight))
        return total if np.isfinite(total) else np.inf

    def newton_step(
        self, z: np.ndarray, eps: float, lo: np.ndarray, hi: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The gradient in ``z`` and a Newton step, the unknowns at a bound that the gradient
        pushes past it held there: of the Hessian where that gives a descent direction (near
        a minimum: quadratic convergence), else of the Hessian with each corner's convexified
        (a descent direction always; far from a minimum the other one may not be)."""
        c = self.corners
        _, g4, h4 = corner_energy(jacobians(self.points(z), c, self.size), eps, True)
        w = c.weight[:, None]
        scale = self._scale(z)[self.local].reshape(-1, 6) * w
        idx = self.index[self.local].reshape(-1, 6)
        keep = idx >= 0
        grad = np.bincount(
            idx[keep], (np.einsum("mj,mjl->ml", g4, self.basis) * scale)[keep], self.n
        )
        held = ((z <= lo) & (grad > 0)) | ((z >= hi) & (grad < 0))
        moving = np.flatnonzero(~held)
        step = np.zeros(self.n)
        for h in (h4, convexified(h4)):
            matrix = self._assemble(h, scale / w, idx)[moving][:, moving]
            with np.errstate(all="ignore"):
                trial = -spsolve(matrix, grad[moving])
            if np.isfinite(trial).all() and float(trial @ grad[moving]) < 0:
                break
        step[moving] = trial
        return grad, step

    def _assemble(self, h4: np.ndarray, scale: np.ndarray, idx: np.ndarray) -> sp.csc_matrix:
        """The Hessian in the unknowns of corner Hessians ``h4`` (m, 4, 4)."""
        w = self.corners.weight[:, None, None]
        local = (np.transpose(self.basis, (0, 2, 1)) @ h4 @ self.basis) * w
        hz = local * scale[:, :, None] * scale[:, None, :]
        rows = np.broadcast_to(idx[:, :, None], hz.shape)
        cols = np.broadcast_to(idx[:, None, :], hz.shape)
        both = (rows >= 0) & (cols >= 0)
        matrix = sp.csc_matrix((hz[both], (rows[both], cols[both])), shape=(self.n, self.n))
        # a loop that nothing holds may turn as a whole: keep that mode determined
        shift = 1e-10 * np.abs(matrix.diagonal()).max(initial=1.0)
        return (matrix + shift * sp.identity(self.n, format="csc")).tocsc()


@dataclass(frozen=True)
class Untangled:
    """Outcome of :func:`untangle`: the unknowns at the end, the rounds of ε run, and whether
    the last round settled with ε negligible and every corner turning the right way."""

    z: np.ndarray
    rounds: int
    converged: bool


def _settle(u: Untangler, z, eps, lo, hi, stop, steps) -> tuple[np.ndarray, bool]:
    """Newton's method at a fixed ε from ``z``, the parameters kept within ``lo``, ``hi``;
    settled when a full step moves no unknown more than ``stop``."""
    energy = u.energy(z, eps)
    for _ in range(steps):
        grad, step = u.newton_step(z, eps, lo, hi)
        small = np.abs(step).max(initial=0.0) <= stop
        t = 1.0
        while t > 1e-12:
            trial = np.clip(z + t * step, lo, hi)
            e = u.energy(trial, eps)
            if e <= energy + 1e-4 * t * float(grad @ step):
                break
            t *= 0.5
        else:
            return z, True  # no descent left along the step: as settled as rounding allows
        z, energy = trial, e
        if small:
            return z, True
    return z, False


def untangle(
    u: Untangler, z: np.ndarray, lo: np.ndarray, hi: np.ndarray, stop: float, rounds: int = 80
) -> Untangled:
    """Minimise the corner energy of ``u`` from the unknowns ``z`` with ε lowered round by
    round, each unknown kept within ``lo`` and ``hi`` (±inf: unbounded).

    Returns
    -------
    Untangled
        Converged when a round at the negligible ε settled (Newton steps below ``stop``) with
        no corner flat or reversed.
    """
    low = float(determinants(u.points(z), u.corners, u.size).min(initial=1.0))
    eps = float(np.sqrt(TINY**2 + 0.04 * min(low, 0.0) ** 2))
    for done in range(1, rounds + 1):
        before = u.energy(z, eps)
        z, settled = _settle(u, z, eps, lo, hi, stop, STEPS if eps <= TINY else ROUND_STEPS)
        after = u.energy(z, eps)
        low = float(determinants(u.points(z), u.corners, u.size).min(initial=1.0))
        if low > 0 and eps <= TINY and settled:
            return Untangled(z, done, True)
        # the rule of Garanzha et al.: the next ε makes χ(low) a fraction of the last one,
        # the fraction set by how much the energy still fell in this round
        sigma = max(1.0 - after / before, SIGMA)
        mu = (1.0 - sigma) * float(_chi(np.array(low), eps)[0])
        eps = 2.0 * np.sqrt(mu * (mu - low)) if low < mu else TINY
    return Untangled(z, rounds, False)
