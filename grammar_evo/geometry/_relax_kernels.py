"""Compiled per-face and per-row loops of the smoothing equations
(:mod:`grammar_evo.geometry.smoothing`) and of Anderson mixing (:mod:`grammar_evo.geometry.
anderson`); the per-point ones of the curves, the surface and the orientation test are in
:mod:`grammar_evo.geometry._shape_kernels`.

The arrays are small (a few hundred faces, a band of a few dozen): numpy's per-call overhead,
not arithmetic, is what these loops save. Each kernel takes contiguous float64 / int64 arrays
so that it compiles once (cached in ``__pycache__``). The areas and gradient repeat the numpy
arithmetic in its order (bit for bit the same); the solves and the mixing sum in another order
than LAPACK / BLAS, so those differ from them at rounding level.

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
def laplacian_entries(pair_a, pair_b, row_index, col_index):
    """Return ``(pair, sign, rows, cols)`` of the Laplacian entries ``(v, w)`` of the corner
    pairs ``(pair_a, pair_b)`` whose ``v`` has a ``row_index`` and ``w`` a ``col_index``
    (both ``>= 0``): the entries ``(a, a)``, ``(b, b)`` (sign +1), ``(a, b)``, ``(b, a)``
    (sign -1) of every pair in turn, each kind over all pairs before the next."""
    n_pairs = pair_a.size
    pair = np.empty(4 * n_pairs, dtype=np.int64)
    sign = np.empty(4 * n_pairs)
    rows = np.empty(4 * n_pairs, dtype=np.int64)
    cols = np.empty(4 * n_pairs, dtype=np.int64)
    count = 0
    for kind in range(4):
        for p in range(n_pairs):
            v = pair_a[p] if kind in (0, 2) else pair_b[p]
            w = pair_a[p] if kind in (0, 3) else pair_b[p]
            r, c = row_index[v], col_index[w]
            if r >= 0 and c >= 0:
                pair[count], sign[count] = p, 1.0 if kind < 2 else -1.0
                rows[count], cols[count] = r, c
                count += 1
    return pair[:count].copy(), sign[:count].copy(), rows[:count].copy(), cols[:count].copy()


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
def advance(z, move, shift, lo, hi, damping):
    """Return ``(g, damped, residual)`` for the relaxation's unknowns ``z`` (the free
    vertices' coordinates, then the sliding ones' parameters): the map value ``g``, ``z``
    moved by ``move`` (nf, 2) and ``shift`` (ns,) with the parameters clipped to
    ``[lo, hi]``, the damped step ``z + damping (g - z)`` and the largest ``|g - z|`` (NaN
    if one is); numpy's arithmetic, element by element."""
    n_moved = move.shape[0] * 2
    g = np.empty(z.size)
    for i in range(move.shape[0]):
        g[2 * i] = z[2 * i] + move[i, 0]
        g[2 * i + 1] = z[2 * i + 1] + move[i, 1]
    for j in range(shift.size):
        x = z[n_moved + j] + shift[j]
        g[n_moved + j] = x if np.isnan(x) else min(max(x, lo[j]), hi[j])
    damped = np.empty(z.size)
    residual = 0.0
    for k in range(z.size):
        d = g[k] - z[k]
        damped[k] = z[k] + damping * d
        size = abs(d)
        if size > residual or np.isnan(size):
            residual = size
    return g, damped, residual
