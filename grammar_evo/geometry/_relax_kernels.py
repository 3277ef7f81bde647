"""Compiled per-face and per-row loops of the relaxation (:mod:`grammar_evo.geometry.smoothing`,
:mod:`grammar_evo.geometry.anderson`).

The arrays are small (a few hundred faces, a band of a few dozen): numpy's per-call overhead,
not arithmetic, is what these loops save. Each kernel takes contiguous float64 / int64 arrays
so that it compiles once (cached in ``__pycache__``).

Banded factors are LAPACK's upper band storage transposed, ``band[j, w + i - j] = U[i, j]``
(the C-ordered view of ``BandedCholesky.factor.T``), so that a column of ``U`` is a row here.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def areas_and_gradient(points, corners, inv_corners, quad, slopes, area, gradient):
    """Fill ``area`` (F,) with the face areas of ``points`` (n, 2) or (n, 3), floored at 1e-12
    of their mean, and ``gradient`` (n, 2) with ``Σ_f A_f (x_v - c_f)`` in plan, plus
    ``slopes`` (n, 2) times its height part where ``slopes`` has n rows (else it has none).

    ``corners`` (4, F) are the face corners, a triangle's last repeated (``quad`` 0 there);
    each term is the numpy version's, ``(x_v - c_f) A_f`` with ``c_f = (x_0 + x_1 + x_2 +
    q x_3) / k_f``, and the sums run over the corners in the order of numpy's ``bincount``
    over ``corners`` flattened, so that the results are bit for bit the same.
    """
    dims = points.shape[1]
    n_faces = corners.shape[1]
    total = 0.0
    for f in range(n_faces):
        c0, c1, c2, c3 = corners[0, f], corners[1, f], corners[2, f], corners[3, f]
        d1x, d1y = points[c2, 0] - points[c0, 0], points[c2, 1] - points[c0, 1]
        d2x, d2y = points[c3, 0] - points[c1, 0], points[c3, 1] - points[c1, 1]
        if dims == 2:
            a = 0.5 * abs(d1x * d2y - d1y * d2x)
        else:
            d1z, d2z = points[c2, 2] - points[c0, 2], points[c3, 2] - points[c1, 2]
            ax = d1y * d2z - d1z * d2y
            ay = d1z * d2x - d1x * d2z
            az = d1x * d2y - d1y * d2x
            a = 0.5 * np.sqrt(ax * ax + ay * ay + az * az)
        area[f] = a
        total += a
    floor = 1e-12 * (total / n_faces) if n_faces else 0.0
    # the terms of each face and corner, then their sums in bincount's order
    parts = np.empty((4, n_faces, dims))
    for f in range(n_faces):
        if area[f] < floor:  # NaN stays NaN, as under np.maximum
            area[f] = floor
        q, a, w = quad[f], area[f], inv_corners[f]
        c0, c1, c2, c3 = corners[0, f], corners[1, f], corners[2, f], corners[3, f]
        for k in range(dims):
            last = points[c3, k] * q
            centre = (points[c0, k] + points[c1, k] + points[c2, k] + last) * w
            parts[0, f, k] = (points[c0, k] - centre) * a
            parts[1, f, k] = (points[c1, k] - centre) * a
            parts[2, f, k] = (points[c2, k] - centre) * a
            parts[3, f, k] = (last - centre * q) * a
    gradient[:] = 0.0
    height = np.zeros(points.shape[0])
    for j in range(4):
        for f in range(n_faces):
            v = corners[j, f]
            gradient[v, 0] += parts[j, f, 0]
            gradient[v, 1] += parts[j, f, 1]
            if dims == 3:
                height[v] += parts[j, f, 2]
    if dims == 3 and slopes.shape[0] == points.shape[0]:
        for v in range(points.shape[0]):
            gradient[v, 0] += slopes[v, 0] * height[v]
            gradient[v, 1] += slopes[v, 1] * height[v]


@njit(cache=True)
def _forward_rows(band, rhs, columns):
    """Solve ``Uᵀ Y = rhs`` in place, row by row; row ``i`` of the solution is solved in its
    first ``columns[i]`` columns only (the others are zero there)."""
    w = band.shape[1] - 1
    for i in range(rhs.shape[0]):
        m = columns[i]
        for k in range(max(0, i - w), i):
            u = band[i, w + k - i]
            for c in range(m):
                rhs[i, c] -= u * rhs[k, c]
        pivot = band[i, w]
        for c in range(m):
            rhs[i, c] /= pivot


@njit(cache=True)
def by_rows(band):
    """The band factor ``U`` row by row: ``rows[k, d] = U[k, k + d]`` (zero past the end)."""
    nb, w = band.shape[0], band.shape[1] - 1
    rows = np.zeros((nb, w + 1))
    for k in range(nb):
        for d in range(min(w + 1, nb - k)):
            rows[k, d] = band[k + d, w - d]
    return rows


@njit(cache=True)
def _forward_pair(rows, x, y):
    """Solve ``Uᵀ [x y] = [x y]`` in place with ``U`` by rows (:func:`by_rows`): each entry
    takes its terms in the order of LAPACK's reference ``dtbsv``, a row of ``U`` at a time so
    that the updates run along contiguous slices (which LLVM vectorises) and no sum waits on
    the last."""
    nb, w = rows.shape[0], rows.shape[1] - 1
    for k in range(nb):
        pivot = rows[k, 0]
        xk, yk = x[k] / pivot, y[k] / pivot
        x[k], y[k] = xk, yk
        m = min(w, nb - 1 - k)
        u, xs, ys = rows[k, 1 : m + 1], x[k + 1 : k + 1 + m], y[k + 1 : k + 1 + m]
        for d in range(m):
            xs[d] -= u[d] * xk
        for d in range(m):
            ys[d] -= u[d] * yk


@njit(cache=True)
def _back_pair(band, x, y):
    """Solve ``U [x y] = [x y]`` in place, in the order of LAPACK's reference ``dtbsv`` (a
    column of ``U``, a row of ``band``, at a time)."""
    nb, w = band.shape[0], band.shape[1] - 1
    for i in range(nb - 1, -1, -1):
        pivot = band[i, w]
        xi, yi = x[i] / pivot, y[i] / pivot
        x[i], y[i] = xi, yi
        lo = max(0, i - w)
        u, xs, ys = band[i, w - i + lo : w], x[lo:i], y[lo:i]
        for k in range(i - lo):
            xs[k] -= u[k] * xi
        for k in range(i - lo):
            ys[k] -= u[k] * yi


@njit(cache=True)
def coupling_half(band, order, scale, rows, cols, values, n_cols):
    """Return ``(half, rank, first, active)``: ``half = R⁻ᵀ P S C`` of the coupling block
    ``C`` (n, n_cols) with ``values`` at ``(rows, cols)`` (duplicates summed) for the scaled
    banded factor ``band`` of the elimination ``order`` and Jacobi ``scale``; its columns
    sorted by the position ``first`` of their first non-zero (``half[:, rank[j]]`` is column
    ``j``), so that row ``i`` of ``half`` is non-zero in its first ``active[i]`` columns only.

    The solve then skips the leading zeros of each column, which the sparse coupling of the
    boundary has all along the band.
    """
    n = order.size
    position = np.empty(n, dtype=np.int64)
    for i in range(n):
        position[order[i]] = i
    start = np.full(n_cols, n, dtype=np.int64)
    for e in range(rows.size):
        p = position[rows[e]]
        if p < start[cols[e]]:
            start[cols[e]] = p
    # the columns by start, ties in column order (an insertion sort: a few dozen columns,
    # and numpy's sorts take seconds to compile)
    by_start = np.arange(n_cols)
    for r in range(1, n_cols):
        c, key = by_start[r], start[by_start[r]]
        q = r
        while q > 0 and start[by_start[q - 1]] > key:
            by_start[q] = by_start[q - 1]
            q -= 1
        by_start[q] = c
    rank = np.empty(n_cols, dtype=np.int64)
    for r in range(n_cols):
        rank[by_start[r]] = r
    half = np.zeros((n, n_cols))
    for e in range(rows.size):
        half[position[rows[e]], rank[cols[e]]] += values[e]
    active = np.zeros(n, dtype=np.int64)
    r = 0
    for i in range(n):
        while r < n_cols and start[by_start[r]] <= i:
            r += 1
        active[i] = r
        s = scale[order[i]]
        for c in range(r):
            half[i, c] *= s
    _forward_rows(band, half, active)
    first = np.empty(n_cols, dtype=np.int64)
    for r in range(n_cols):
        first[r] = start[by_start[r]]
    return half, rank, first, active


@njit(cache=True)
def sliding_block(gram, rank, a, b, values, tangents):
    """Return the Schur complement ``(L_ss - gram) ∘ (T Tᵀ)`` of the sliding shifts, in the
    sorted order of ``gram`` (``rank``), from the sliding block's ``values`` at ``(a, b)``
    (duplicates summed) and the unit ``tangents`` (ns, 2) in the original order, with a
    1e-10 × its largest diagonal entry added to the diagonal (a loop that nothing pins may
    turn as a whole: that mode stays determined)."""
    ns = rank.size
    schur = np.zeros((ns, ns))
    for e in range(a.size):
        schur[rank[a[e]], rank[b[e]]] += values[e]
    for i in range(ns):
        ri = rank[i]
        for j in range(ns):
            rj = rank[j]
            dot = tangents[i, 0] * tangents[j, 0] + tangents[i, 1] * tangents[j, 1]
            schur[ri, rj] = (schur[ri, rj] - gram[ri, rj]) * dot
    largest = 0.0
    for i in range(ns):
        largest = max(largest, abs(schur[i, i]))
    for i in range(ns):
        schur[i, i] += 1e-10 * largest
    return schur


@njit(cache=True)
def coupled_step(gradient, free, factor, order, scale, coupling, sliding, tangents):
    """Return the moves (nf, 2) of the ``free`` vertices and the shifts (ns,) of the
    ``sliding`` ones that zero the plan ``gradient`` (n, 2) of the joint equations.

    ``factor = (band, rows)`` is the interior's factor (:func:`by_rows`), its elimination
    ``order`` and Jacobi ``scale`` per free vertex; ``coupling = (half, half_t, rank, first,
    active, lower)`` holds :func:`coupling_half`'s results, ``half`` transposed and the lower
    Cholesky factor of the sliding block's Schur complement in the sorted order; ``tangents``
    (ns, 2) are the unit tangents of the sliding vertices.
    """
    band, rows = factor
    half, half_t, rank, first, active, lower = coupling
    nf, ns = order.size, rank.size
    x, y = np.empty(nf), np.empty(nf)
    for i in range(nf):
        v, s = free[order[i]], -scale[order[i]]
        x[i] = gradient[v, 0] * s
        y[i] = gradient[v, 1] * s
    _forward_pair(rows, x, y)
    # the shifts: the pull of the interior on each sliding vertex, along its tangent, through
    # the Schur complement's two triangular solves (in the sorted order)
    pull_x, pull_y = np.zeros(ns), np.zeros(ns)
    for i in range(nf):
        xi, yi = x[i], y[i]
        for r in range(active[i]):
            pull_x[r] += half[i, r] * xi
            pull_y[r] += half[i, r] * yi
    shift = np.empty(ns)
    for j in range(ns):
        r, v = rank[j], sliding[j]
        along = (gradient[v, 0] + pull_x[r]) * tangents[j, 0]
        shift[r] = -(along + (gradient[v, 1] + pull_y[r]) * tangents[j, 1])
    for r in range(ns):
        acc = shift[r]
        for k in range(r):
            acc -= lower[r, k] * shift[k]
        shift[r] = acc / lower[r, r]
    for r in range(ns - 1, -1, -1):
        shift[r] /= lower[r, r]
        sr = shift[r]
        for k in range(r):
            shift[k] -= lower[r, k] * sr
    # the interior carried by the shifts, then the back half of the interior solve
    for j in range(ns):
        r = rank[j]
        cx, cy = shift[r] * tangents[j, 0], shift[r] * tangents[j, 1]
        h, xs, ys = half_t[r, first[r] :], x[first[r] :], y[first[r] :]
        for i in range(h.size):
            xs[i] -= h[i] * cx
        for i in range(h.size):
            ys[i] -= h[i] * cy
    _back_pair(band, x, y)
    move = np.empty((nf, 2))
    for i in range(nf):
        s = scale[order[i]]
        move[order[i], 0] = x[i] * s
        move[order[i], 1] = y[i] * s
    out = np.empty(ns)
    for j in range(ns):
        out[j] = shift[rank[j]]
    return move, out


@njit(cache=True)
def _dot(a, b):
    """``a · b`` by four interleaved partial sums (a fixed order: the same result every run),
    so that the additions do not wait on each other."""
    n = a.size
    s0 = s1 = s2 = s3 = 0.0
    for k in range(0, n - 3, 4):
        s0 += a[k] * b[k]
        s1 += a[k + 1] * b[k + 1]
        s2 += a[k + 2] * b[k + 2]
        s3 += a[k + 3] * b[k + 3]
    for k in range(n - n % 4, n):
        s0 += a[k] * b[k]
    return (s0 + s1) + (s2 + s3)


@njit(cache=True)
def anderson_mix(z, g, last_f, last_g, df, dg, gram, count, head):
    """One Anderson mix (:class:`~grammar_evo.geometry.anderson.AndersonMixer`): return
    ``(f, mixed, count, head)`` with the residual ``f = g - z`` and the mixed iterate (empty
    where there is no history yet or the mix is not finite).

    The differences of the residuals and map values since ``(last_f, last_g)`` (empty: none)
    go into the ring of rows ``df``, ``dg`` (depth, n), ``count`` of them held from row
    ``head`` on (the oldest), the newest replacing the oldest once the ring is full; ``gram``
    (depth, depth) holds their inner products by row, so that only the newest one's are
    computed.
    """
    depth, n = df.shape
    # explicit loops rather than array expressions throughout: each of those compiles a
    # loop nest of its own, which costs seconds at the first call
    f = np.empty(n)
    for k in range(n):
        f[k] = g[k] - z[k]
    if last_f.size:
        if count < depth:
            new = (head + count) % depth
            count += 1
        else:
            new = head
            head = (head + 1) % depth
        for k in range(n):
            df[new, k] = f[k] - last_f[k]
            dg[new, k] = g[k] - last_g[k]
        for i in range(count):
            slot = (head + i) % depth
            gram[new, slot] = gram[slot, new] = _dot(df[new], df[slot])
    if count == 0:
        return f, np.empty(0), count, head
    slots = np.empty(count, dtype=np.int64)
    for i in range(count):
        slots[i] = (head + i) % depth
    # least squares min |f - dfᵀ γ| by its (tiny, regularised) normal equations, by Gaussian
    # elimination with partial pivoting
    system = np.empty((count, count + 1))
    trace = 0.0
    for i in range(count):
        trace += gram[slots[i], slots[i]]
    for i in range(count):
        for j in range(count):
            system[i, j] = gram[slots[i], slots[j]]
        system[i, i] += 1e-12 * trace + 1e-300
        system[i, count] = _dot(df[slots[i]], f)
    for c in range(count):
        best = c
        for r in range(c + 1, count):
            if abs(system[r, c]) > abs(system[best, c]):
                best = r
        for j in range(count + 1):
            swap = system[c, j]
            system[c, j] = system[best, j]
            system[best, j] = swap
        pivot = system[c, c]
        if pivot == 0.0:  # no mix (a NaN one fails the finiteness test below)
            return f, np.empty(0), count, head
        for r in range(c + 1, count):
            factor = system[r, c] / pivot
            for j in range(c, count + 1):
                system[r, j] -= factor * system[c, j]
    mixed = np.empty(n)
    for k in range(n):
        mixed[k] = g[k]
    for c in range(count - 1, -1, -1):
        acc = system[c, count]
        for j in range(c + 1, count):
            acc -= system[c, j] * system[j, count]
        system[c, count] = gamma = acc / system[c, c]
        row = dg[slots[c]]
        for k in range(mixed.size):
            mixed[k] -= gamma * row[k]
    for k in range(mixed.size):
        if not np.isfinite(mixed[k]):
            return f, np.empty(0), count, head
    return f, mixed, count, head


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
