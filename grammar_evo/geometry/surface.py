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
from grammar_evo.geometry import _shape_kernels as kernels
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
    _power: np.ndarray = field(init=False, repr=False, compare=False)
    _du: np.ndarray = field(init=False, repr=False, compare=False)
    _origin: np.ndarray = field(init=False, repr=False, compare=False)
    _size: np.ndarray = field(init=False, repr=False, compare=False)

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
        # the height as a polynomial Σ P_kl u^k v^l: a lift is then two small matrix
        # products, a fraction of the cost of the Bernstein bases (a cubic loses no digits;
        # rounding grows with the degree, to about 1e-11 of the control heights at 7)
        power = _to_power(net.shape[0] - 1).T @ net @ _to_power(net.shape[1] - 1)
        object.__setattr__(self, "_power", power)
        object.__setattr__(self, "_du", np.arange(1.0, power.shape[0])[:, None] * power[1:])
        object.__setattr__(self, "_origin", np.array(self.origin))
        object.__setattr__(self, "_size", np.array(self.size))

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
        return self._heights(xy, _NO_SLOPES)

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
        slopes = np.empty((len(xy), 2))
        return self._heights(xy, slopes), slopes

    def _heights(self, xy: np.ndarray, slopes: np.ndarray) -> np.ndarray:
        # compiled, point by point: the numpy version's small products and temporaries cost
        # more than the arithmetic at a few hundred points
        return kernels.patch_heights(
            np.ascontiguousarray(xy, dtype=float).reshape(-1, 2),
            self._origin,
            self._size,
            self._power,
            self._du,
            slopes,
        )

    def lift(self, mesh: DenseMesh) -> DenseMesh:
        """Return ``mesh`` with each vertex raised to the surface above its plan position."""
        xy = mesh.vertices[:, :2]
        return mesh.with_vertices(np.column_stack([xy, self.height(xy)]))


_NO_SLOPES = np.zeros((0, 2))


def _to_power(degree: int) -> np.ndarray:
    """The matrix M (degree + 1, degree + 1) with ``B_i(t) = Σ_k M_ik t^k`` for the Bernstein
    basis of ``degree``: ``M_ik = C(d, i) C(d - i, k - i) (-1)^(k - i)`` for ``k >= i``."""
    out = np.zeros((degree + 1, degree + 1))
    for i in range(degree + 1):
        for k in range(i, degree + 1):
            out[i, k] = comb(degree, i) * comb(degree - i, k - i) * (-1.0) ** (k - i)
    return out


def pillow_patch(
    span: float = 10.0, height: float = 2.0, origin: tuple[float, float] = (0.0, 0.0)
) -> BezierPatch:
    """Return the bicubic pillow over the square ``origin + [0, span]²``: corners at z = 0,
    centre at ``height``, the other twelve control points at ``16/15 × height``."""
    h = 16.0 / 15.0 * height
    net = np.full((4, 4), h)
    net[[0, 0, 3, 3], [0, 3, 0, 3]] = 0.0
    return BezierPatch(tuple(map(tuple, net.tolist())), origin=origin, size=(span, span))
