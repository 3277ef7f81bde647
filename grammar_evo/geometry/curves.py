"""Closed plan curves on which boundary vertices slide, parametrised by arc length.

A curve runs counter-clockwise; the parameter ``s`` is the arc length from its start, taken
modulo :attr:`BoundaryCurve.length`. A curve may have *corners* (parameters where the tangent
jumps, like a square's): the relaxation pins a coarse boundary vertex on each.

:class:`Ellipse` is exact (points lie on the ellipse; the arc-length table only spaces them);
:class:`Polygon` is any closed polyline, the general interface for a boundary given as samples.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from grammar_evo.errors import ConfigError
from grammar_evo.geometry import _shape_kernels as kernels

_ELLIPSE_SAMPLES = 4096


class BoundaryCurve(ABC):
    """A closed counter-clockwise plan curve parametrised by arc length."""

    @property
    @abstractmethod
    def length(self) -> float:
        """Total arc length."""

    @property
    def corners(self) -> np.ndarray:
        """Sorted arc-length parameters of the corners (empty for a smooth curve)."""
        return np.zeros(0)

    @abstractmethod
    def point(self, s: np.ndarray) -> np.ndarray:
        """Points (n, 2) at parameters ``s`` (any real values, taken modulo the length)."""

    @abstractmethod
    def tangent(self, s: np.ndarray) -> np.ndarray:
        """Unit tangents (n, 2) at parameters ``s`` (the outgoing one at a corner)."""

    @abstractmethod
    def project(self, xy: np.ndarray) -> np.ndarray:
        """Parameters (n,) in ``[0, length)`` of the curve points closest to ``xy`` (n, 2)."""


@dataclass(frozen=True)
class Ellipse(BoundaryCurve):
    """The ellipse with semi-axes ``a`` (along x) and ``b`` (along y) about ``centre``.

    ``s = 0`` is the point ``centre + (a, 0)``.
    """

    a: float
    b: float
    centre: tuple[float, float] = (0.0, 0.0)
    _angles: np.ndarray = field(init=False, repr=False, compare=False)
    _lengths: np.ndarray = field(init=False, repr=False, compare=False)
    _samples: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (self.a > 0 and self.b > 0 and np.isfinite(self.a) and np.isfinite(self.b)):
            raise ConfigError(
                f"Ellipse semi-axes must be finite and positive, got a={self.a}, b={self.b}"
            )
        object.__setattr__(self, "centre", (float(self.centre[0]), float(self.centre[1])))
        angles = np.linspace(0.0, 2 * np.pi, _ELLIPSE_SAMPLES + 1)
        # arc length by Simpson's rule on each sample interval (speed at the midpoints)
        mid = 0.5 * (angles[1:] + angles[:-1])
        speed = np.hypot(self.a * np.sin(angles), self.b * np.cos(angles))
        speed_mid = np.hypot(self.a * np.sin(mid), self.b * np.cos(mid))
        step = np.diff(angles)
        lengths = np.concatenate(
            [[0.0], np.cumsum(step / 6 * (speed[:-1] + 4 * speed_mid + speed[1:]))]
        )
        object.__setattr__(self, "_angles", angles)
        object.__setattr__(self, "_lengths", lengths)
        samples = np.linspace(0.0, 2 * np.pi, 256, endpoint=False)
        object.__setattr__(
            self,
            "_samples",
            np.column_stack([samples, self.a * np.cos(samples), self.b * np.sin(samples)]),
        )

    @property
    def length(self) -> float:
        return float(self._lengths[-1])

    def point(self, s: np.ndarray) -> np.ndarray:
        return self._points(s, False)

    def tangent(self, s: np.ndarray) -> np.ndarray:
        return self._points(s, True)

    def _points(self, s: np.ndarray, tangents: bool) -> np.ndarray:
        # compiled: the numpy version's dozen calls cost more than the points at these sizes
        return kernels.ellipse_points(
            np.ascontiguousarray(s, dtype=float).reshape(-1),
            self.length,
            self._lengths,
            self._angles,
            np.array([self.a, self.b], dtype=float),
            np.array(self.centre, dtype=float),
            tangents,
        )

    def project(self, xy: np.ndarray) -> np.ndarray:
        # Newton on the angle from the closest of 256 samples, so that it settles on the
        # nearest point and not on another stationary one (the farthest, for a point near
        # the centre); compiled, all points stepping together as the numpy version did
        p = np.asarray(xy, dtype=float).reshape(-1, 2) - self.centre
        return kernels.ellipse_project(
            p, np.array([self.a, self.b]), self._samples, self._angles, self._lengths
        )


@dataclass(frozen=True)
class Polygon(BoundaryCurve):
    """A closed polyline through ``points`` (counter-clockwise, the start not repeated).

    Vertices where the polyline turns by at least ``corner_angle`` degrees are corners.
    ``s = 0`` is the first point.

    Raises
    ------
    ConfigError
        If there are fewer than three points, a point is not finite, two consecutive points
        coincide, or the polyline runs clockwise.
    """

    points: tuple[tuple[float, float], ...]
    corner_angle: float = 30.0
    _xy: np.ndarray = field(init=False, repr=False, compare=False)
    _lengths: np.ndarray = field(init=False, repr=False, compare=False)
    _corners: np.ndarray = field(init=False, repr=False, compare=False)
    _unit: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        xy = np.array(self.points, dtype=float)
        if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) < 3:
            raise ConfigError(f"Polygon needs at least three 2D points, got shape {xy.shape}")
        if not np.isfinite(xy).all():
            raise ConfigError("Polygon points must be finite")
        object.__setattr__(self, "points", tuple(map(tuple, xy.tolist())))
        seg = np.roll(xy, -1, axis=0) - xy
        seg_len = np.linalg.norm(seg, axis=1)
        if np.any(seg_len <= 0):
            i = int(np.flatnonzero(seg_len <= 0)[0])
            raise ConfigError(f"Polygon points {i} and {(i + 1) % len(xy)} coincide")
        area = 0.5 * np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1])
        if area <= 0:
            raise ConfigError("Polygon points must run counter-clockwise")
        before = np.roll(seg, 1, axis=0)
        turn = np.degrees(
            np.abs(
                np.arctan2(
                    before[:, 0] * seg[:, 1] - before[:, 1] * seg[:, 0],
                    np.sum(before * seg, axis=1),
                )
            )
        )
        lengths = np.concatenate([[0.0], np.cumsum(seg_len)])
        object.__setattr__(self, "_xy", np.vstack([xy, xy[:1]]))
        object.__setattr__(self, "_lengths", lengths)
        object.__setattr__(self, "_corners", lengths[:-1][turn >= self.corner_angle])
        object.__setattr__(self, "_unit", seg / seg_len[:, None])

    @property
    def length(self) -> float:
        return float(self._lengths[-1])

    @property
    def corners(self) -> np.ndarray:
        return self._corners

    def point(self, s: np.ndarray) -> np.ndarray:
        return self._points(s, False)

    def tangent(self, s: np.ndarray) -> np.ndarray:
        return self._points(s, True)

    def _points(self, s: np.ndarray, tangents: bool) -> np.ndarray:
        return kernels.polygon_points(
            np.ascontiguousarray(s, dtype=float).reshape(-1),
            self._lengths,
            self._xy,
            self._unit,
            tangents,
        )

    def project(self, xy: np.ndarray) -> np.ndarray:
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        a, b = self._xy[:-1], self._xy[1:]
        ab = b - a
        t = np.einsum("nsk,sk->ns", p[:, None, :] - a[None], ab) / np.sum(ab * ab, axis=1)
        t = np.clip(t, 0.0, 1.0)
        closest = a[None] + t[..., None] * ab[None]
        dist = np.sum((closest - p[:, None, :]) ** 2, axis=2)
        seg = np.argmin(dist, axis=1)
        rows = np.arange(len(p))
        s = self._lengths[seg] + t[rows, seg] * np.linalg.norm(ab[seg], axis=1)
        return np.mod(s, self.length)


def rectangle(width: float, height: float, origin: tuple[float, float] = (0.0, 0.0)) -> Polygon:
    """Return the rectangle ``[x0, x0 + width] × [y0, y0 + height]``, its four corners pinned
    (``s = 0`` at the origin corner).

    Raises
    ------
    ConfigError
        If a side is not positive.
    """
    if not (width > 0 and height > 0):
        raise ConfigError(f"rectangle sides must be positive, got {width} × {height}")
    x0, y0 = origin
    return Polygon(((x0, y0), (x0 + width, y0), (x0 + width, y0 + height), (x0, y0 + height)))


def square(size: float, origin: tuple[float, float] = (0.0, 0.0)) -> Polygon:
    """Return the square ``[x0, x0 + size] × [y0, y0 + size]`` (see :func:`rectangle`)."""
    return rectangle(size, size, origin)
