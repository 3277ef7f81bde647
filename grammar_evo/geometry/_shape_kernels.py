"""Compiled per-point loops of the shapes the relaxation works on: the boundary curves'
points, tangents and projections (:mod:`grammar_evo.geometry.curves`), the surface patch's
heights and slopes (:mod:`grammar_evo.geometry.surface`) and the orientation test of
:func:`grammar_evo.geometry.relax.orientation_defects`.

Each repeats the numpy code it replaces in the same order of operations (``numpy.mod`` and
``numpy.interp`` included): the same results bit for bit, except the patch's polynomial sums,
which BLAS ordered otherwise (rounding level). Each kernel takes contiguous float64 / int64
arrays so that it compiles once (cached in ``__pycache__``).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _wrap(s, length):
    """``s`` modulo ``length`` as ``numpy.mod`` rounds it (the sign of ``length``)."""
    mod = np.fmod(s, length)
    if mod == 0.0:
        return 0.0
    if (mod < 0.0) != (length < 0.0):
        mod += length
    return mod


@njit(cache=True)
def _after(xp, x):
    """``numpy.searchsorted(xp, x, side="right")`` for one ``x``."""
    lo, hi = 0, xp.size
    while lo < hi:
        mid = (lo + hi) // 2
        if x < xp[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True)
def _interp(x, xp, fp):
    """``numpy.interp(x, xp, fp)`` for one ``x`` in ``[xp[0], xp[-1]]``, by its arithmetic."""
    last = xp.size - 1
    if x >= xp[last]:
        return fp[last]
    j = _after(xp, x) - 1
    if j < 0:
        return fp[0]
    if xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    out = slope * (x - xp[j]) + fp[j]
    if np.isnan(out):
        out = slope * (x - xp[j + 1]) + fp[j + 1]
        if np.isnan(out) and fp[j] == fp[j + 1]:
            out = fp[j]
    return out


@njit(cache=True)
def ellipse_points(s, length, lengths, angles, axes, centre, tangents):
    """Points (n, 2) of the ellipse with semi-axes ``axes`` about ``centre`` at arc-length
    parameters ``s`` (the angle interpolated in the table ``lengths`` -> ``angles``), or with
    ``tangents`` its unit tangents there."""
    out = np.empty((s.size, 2))
    a, b = axes[0], axes[1]
    for i in range(s.size):
        t = _interp(_wrap(s[i], length), lengths, angles)
        if tangents:
            dx, dy = -a * np.sin(t), b * np.cos(t)
            speed = np.hypot(dx, dy)
            out[i, 0], out[i, 1] = dx / speed, dy / speed
        else:
            out[i, 0], out[i, 1] = centre[0] + a * np.cos(t), centre[1] + b * np.sin(t)
    return out


@njit(cache=True)
def polygon_points(s, lengths, xy, unit, tangents):
    """Points (n, 2) of the closed polyline through ``xy`` (its start repeated at the end) at
    arc-length parameters ``s`` (``lengths`` at its points), or with ``tangents`` the unit
    direction ``unit`` of the side each lies on (the outgoing one at a corner)."""
    out = np.empty((s.size, 2))
    length = lengths[lengths.size - 1]
    for i in range(s.size):
        x = _wrap(s[i], length)
        if tangents:
            j = min(max(_after(lengths, x) - 1, 0), unit.shape[0] - 1)
            out[i, 0], out[i, 1] = unit[j, 0], unit[j, 1]
        else:
            out[i, 0] = _interp(x, lengths, xy[:, 0])
            out[i, 1] = _interp(x, lengths, xy[:, 1])
    return out


@njit(cache=True)
def patch_heights(xy, origin, size, power, du, slopes):
    """Heights (n,) of the power-basis patch ``Σ power[k, l] u^k v^l`` over plan points
    ``xy`` (n, 2), clamped to the patch rectangle (``origin``, ``size``); with ``slopes``
    (n, 2) (else (0, 2)) also filled with ``(∂z/∂x, ∂z/∂y)``, ``du = ∂power/∂u``."""
    m, n = power.shape
    height = np.empty(xy.shape[0])
    along = np.empty(n)  # the polynomial in v at this u
    for p in range(xy.shape[0]):
        u = min(max((xy[p, 0] - origin[0]) / size[0], 0.0), 1.0)
        v = min(max((xy[p, 1] - origin[1]) / size[1], 0.0), 1.0)
        for ll in range(n):
            acc, uk = 0.0, 1.0
            for k in range(m):
                acc += power[k, ll] * uk
                uk *= u
            along[ll] = acc
        z, vl = 0.0, 1.0
        for ll in range(n):
            z += along[ll] * vl
            vl *= v
        height[p] = z
        if slopes.shape[0]:
            dx, dy, vl, vd = 0.0, 0.0, 1.0, 1.0
            for ll in range(n):
                acc, uk = 0.0, 1.0
                for k in range(m - 1):
                    acc += du[k, ll] * uk
                    uk *= u
                dx += acc * vl
                if ll:
                    dy += along[ll] * (vd * ll)
                    vd *= v
                vl *= v
            slopes[p, 0], slopes[p, 1] = dx / size[0], dy / size[1]
    return height


@njit(cache=True)
def ellipse_project(p, axes, samples, angles, lengths):
    """Arc-length parameters of the points of the ellipse with semi-axes ``axes`` (about the
    origin) closest to ``p`` (n, 2): Newton on the angle from the closest of the ``samples``
    (k, 3: angle, ``a cos``, ``b sin``), all points stepping until every step is below 1e-13
    (at most 30 steps), then the angle interpolated in the table ``angles`` -> ``lengths``."""
    a, b = axes[0], axes[1]
    n = p.shape[0]
    t = np.empty(n)
    for i in range(n):
        best, where = np.inf, 0
        for j in range(samples.shape[0]):
            dx, dy = samples[j, 1] - p[i, 0], samples[j, 2] - p[i, 1]
            dist = dx * dx + dy * dy
            if dist < best:
                best, where = dist, j
        t[i] = samples[where, 0]
    for _ in range(30):
        settled = True
        for i in range(n):
            c, s = np.cos(t[i]), np.sin(t[i])
            ex, ey = a * c - p[i, 0], b * s - p[i, 1]
            # d/dt of |P(t) - p|² / 2 and its derivative
            g = ex * (-a * s) + ey * (b * c)
            h = (a * s) * (a * s) + (b * c) * (b * c) + ex * (-a * c) + ey * (-b * s)
            step = g / h if h > 0 else 0.1 * np.sign(g)
            t[i] = t[i] - min(max(step, -0.5), 0.5)
            settled = settled and abs(step) < 1e-13
        if settled:
            break
    out = np.empty(n)
    for i in range(n):
        out[i] = _interp(_wrap(t[i], 2 * np.pi), angles, lengths)
    return out


@njit(cache=True)
def orientation_masks(xy, faces, is_triangle, tol):
    """``(inverted, reflex)`` masks of the faces (F, 4) of plan points ``xy`` (n, 2) (see
    :func:`grammar_evo.geometry.relax.orientation_defects`; reflex faces may be inverted)."""
    n_faces = faces.shape[0]
    area = np.empty(n_faces)
    edge = np.empty((n_faces, 4))
    cross = np.empty((n_faces, 4))
    total_area, total_edge, n_edges = 0.0, 0.0, 0
    for f in range(n_faces):
        x0, x1, x2, x3 = (
            xy[faces[f, 0], 0],
            xy[faces[f, 1], 0],
            xy[faces[f, 2], 0],
            xy[faces[f, 3], 0],
        )
        y0, y1, y2, y3 = (
            xy[faces[f, 0], 1],
            xy[faces[f, 1], 1],
            xy[faces[f, 2], 1],
            xy[faces[f, 3], 1],
        )
        area[f] = 0.5 * ((x2 - x0) * (y3 - y1) - (y2 - y0) * (x3 - x1))
        total_area += abs(area[f])
        xs, ys = (x0, x1, x2, x3), (y0, y1, y2, y3)
        for j in range(4):
            nxt, prv = (j + 1) % 4, (j + 3) % 4
            out_x, out_y = xs[nxt] - xs[j], ys[nxt] - ys[j]
            in_x, in_y = xs[j] - xs[prv], ys[j] - ys[prv]
            edge[f, j] = np.hypot(out_x, out_y)
            cross[f, j] = in_x * out_y - in_y * out_x
            # a triangle's padding edge (c, c) is no edge
            if not (is_triangle[f] and j == 2) and np.isfinite(edge[f, j]):
                total_edge += edge[f, j]
                n_edges += 1
    mean_edge = total_edge / n_edges if n_edges else 1.0
    mean_area = total_area / n_faces if n_faces else 1.0
    inverted = np.zeros(n_faces, dtype=np.bool_)
    reflex = np.zeros(n_faces, dtype=np.bool_)
    for f in range(n_faces):
        bad = area[f] <= tol * mean_area
        for j in range(4):
            if not (is_triangle[f] and j == 2) and edge[f, j] <= tol * mean_edge:
                bad = True
            if cross[f, j] < -tol * (edge[f, (j + 3) % 4] * edge[f, j]):
                reflex[f] = not is_triangle[f]
        inverted[f] = bad
    return inverted, reflex
