"""Height fields for lifting plan meshes: tensor-product Bézier patches over a rectangle.

The control points of a :class:`BezierPatch` are evenly spaced in plan over its rectangle, so
its x and y are linear in the parameters ``(u, v)``: a plan point maps to the parameters by
scaling, and lifting is ``(x, y) -> (x, y, z(u, v))``, exact, with no inversion. (A NURBS with
unit weights and a single-span clamped knot vector is such a Bézier patch.)

The pillow of the paper (section 3.2.1: a 10 m square, 2 m high, its four corners on the
ground) is :func:`pillow_patch`: bicubic, the four corner control points at z = 0 and the
twelve others at one height ``h``. With the cubic Bernstein weights at ``1/2``,
``(1/8, 3/8, 3/8, 1/8)``, the centre height is ``h (1 - 4/64) = 15 h / 16``, so
``h = 16/15 × height``; each free edge is an arch ``3 h u (1 - u)`` rising to
``3 h / 4 = 0.8 × height`` (1.6 m) at mid-span.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import comb

import numpy as np

from grammar_evo.errors import ConfigError, GeometryError
from grammar_evo.geometry.dense import DenseMesh


@dataclass(frozen=True)
class BezierPatch:
    """The height field of a Bézier patch with control heights ``control_z[i][j]`` at plan
    points ``(x0 + i W / m, y0 + j H / n)`` (degree ``m`` in x, ``n`` in y).

    Raises
    ------
    ConfigError
        If the net is not a rectangular table of at least 2 × 2 finite heights or the
        rectangle has a non-positive side.
    """

    control_z: tuple[tuple[float, ...], ...]
    origin: tuple[float, float] = (0.0, 0.0)
    size: tuple[float, float] = (10.0, 10.0)
    _net: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        net = np.array(self.control_z, dtype=float)
        if net.ndim != 2 or min(net.shape) < 2 or not np.isfinite(net).all():
            raise ConfigError(
                f"control_z must be a table of at least 2 × 2 finite heights, got shape {net.shape}"
            )
        if not (self.size[0] > 0 and self.size[1] > 0):
            raise ConfigError(f"patch size must be positive, got {self.size}")
        object.__setattr__(self, "control_z", tuple(map(tuple, net.tolist())))
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))
        object.__setattr__(self, "size", (float(self.size[0]), float(self.size[1])))
        object.__setattr__(self, "_net", net)

    def parameters(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Parameters ``(u, v)`` in [0, 1] of plan points (n, 2)."""
        xy = np.asarray(xy, dtype=float)
        return (
            (xy[:, 0] - self.origin[0]) / self.size[0],
            (xy[:, 1] - self.origin[1]) / self.size[1],
        )

    def clamp(self, xy: np.ndarray) -> np.ndarray:
        """Plan points (n, 2) moved to the nearest point of the patch rectangle."""
        lo = np.asarray(self.origin)
        return np.clip(np.asarray(xy, dtype=float), lo, lo + np.asarray(self.size))

    def height(self, xy: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Heights (n,) over plan points (n, 2).

        Raises
        ------
        GeometryError
            If a point lies outside the patch rectangle (beyond ``tol`` × its size).
        """
        u, v = self.parameters(xy)
        outside = (u < -tol) | (u > 1 + tol) | (v < -tol) | (v > 1 + tol)
        if outside.any():
            i = int(np.flatnonzero(outside)[0])
            raise GeometryError(
                f"plan point {i} {np.asarray(xy)[i].tolist()} lies outside the surface patch"
            )
        u, v = np.clip(u, 0.0, 1.0), np.clip(v, 0.0, 1.0)
        return np.einsum(
            "ki,ij,kj->k",
            _bernstein(self._net.shape[0] - 1, u),
            self._net,
            _bernstein(self._net.shape[1] - 1, v),
        )

    def slopes(self, xy: np.ndarray) -> np.ndarray:
        """Slopes ``(∂z/∂x, ∂z/∂y)`` (n, 2) at plan points (n, 2) (clamped to the patch).

        Examples
        --------
        >>> from grammar_evo.geometry.surface import pillow_patch
        >>> slopes = pillow_patch(10.0, 2.0).slopes(np.array([[5.0, 5.0], [0.0, 5.0]]))
        >>> np.abs(slopes).round(6).tolist()  # flat at the crown; 3 h (1/8 + 1/8) / 10 across
        [[0.0, 0.0], [0.16, 0.0]]
        """
        return self.height_and_slopes(xy)[1]

    def height_and_slopes(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Heights (n,) and slopes (n, 2) at plan points (n, 2) clamped to the patch, from
        one evaluation of the basis (the relaxation needs both at every step)."""
        u, v = self.parameters(xy)
        u, v = np.clip(u, 0.0, 1.0), np.clip(v, 0.0, 1.0)
        m, n = self._net.shape[0] - 1, self._net.shape[1] - 1
        if m == n:
            # one table of powers for both directions: the basis costs little per point
            k = len(u)
            basis, slope = _basis_and_derivative(m, np.concatenate([u, v]))
            bu, bv, du, dv = basis[:k], basis[k:], slope[:k], slope[k:]
        else:
            (bu, du), (bv, dv) = _basis_and_derivative(m, u), _basis_and_derivative(n, v)
        row = bu @ self._net  # (k, n + 1): the heights along v at each u
        height = np.einsum("kj,kj->k", row, bv)
        dz_du = np.einsum("kj,kj->k", du @ self._net, bv)
        dz_dv = np.einsum("kj,kj->k", row, dv)
        return height, np.column_stack([dz_du / self.size[0], dz_dv / self.size[1]])

    def lift(self, mesh: DenseMesh) -> DenseMesh:
        """Return ``mesh`` with each vertex raised to the surface above its plan position."""
        xy = mesh.vertices[:, :2]
        return mesh.with_vertices(np.column_stack([xy, self.height(xy)]))


def _bernstein(degree: int, t: np.ndarray) -> np.ndarray:
    """Bernstein basis values (n, degree + 1) at parameters ``t`` (n,)."""
    coeff = np.array([comb(degree, i) for i in range(degree + 1)], dtype=float)
    # powers by running products: float ** int array costs a pow call per entry
    ones = np.ones((len(t), 1))
    up = np.cumprod(np.hstack([ones, np.repeat(t[:, None], degree, axis=1)]), axis=1)
    down = np.cumprod(np.hstack([ones, np.repeat(1.0 - t[:, None], degree, axis=1)]), axis=1)
    return coeff * up * down[:, ::-1]


def _basis_and_derivative(degree: int, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bernstein basis values and their derivatives (n, degree + 1) at ``t`` (n,), from one
    table of powers: ``d B_i^m / dt = m (B_{i-1}^{m-1} - B_i^{m-1})``."""
    # powers by running products, column by column: float ** int costs a pow per entry
    up, down = np.empty((degree + 1, len(t))), np.empty((degree + 1, len(t)))
    up[0] = down[0] = 1.0
    s = 1.0 - t
    for k in range(1, degree + 1):
        up[k] = up[k - 1] * t
        down[k] = down[k - 1] * s
    basis = np.empty((degree + 1, len(t)))
    lower = np.zeros((degree + 2, len(t)))  # B^{m-1}, padded with a zero at either end
    for i in range(degree + 1):
        basis[i] = comb(degree, i) * up[i] * down[degree - i]
        if i < degree:
            lower[i + 1] = comb(degree - 1, i) * up[i] * down[degree - 1 - i]
    return basis.T, degree * (lower[:-1] - lower[1:]).T


def pillow_patch(
    span: float = 10.0, height: float = 2.0, origin: tuple[float, float] = (0.0, 0.0)
) -> BezierPatch:
    """Return the bicubic pillow over the square ``origin + [0, span]²``: corners at z = 0,
    centre at ``height``, the other twelve control points at ``16/15 × height``."""
    h = 16.0 / 15.0 * height
    net = np.full((4, 4), h)
    net[[0, 0, 3, 3], [0, 3, 0, 3]] = 0.0
    return BezierPatch(tuple(map(tuple, net.tolist())), origin=origin, size=(span, span))
