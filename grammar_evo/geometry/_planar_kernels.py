"""Compiled per-quad and per-incidence loops of the planarisation
(:mod:`grammar_evo.geometry.planarise`, :mod:`grammar_evo.geometry.planar_newton`).

The arrays are small (a few hundred quads, a band of a few dozen): numpy's per-call overhead,
not arithmetic, is what these loops save. Each kernel takes contiguous float64 / int64 arrays
so that it compiles once (cached in ``__pycache__``). The loops do numpy's arithmetic in
numpy's order (sums as ``bincount``, ``einsum`` and numpy's pairwise reductions add, dot
products by BLAS through ``np.dot``), so that the iterates are the same bit for bit; the
banded solves stay LAPACK's, called between the kernels.

Incidences are the (quad, corner) pairs of moved vertices, grouped by vertex; vectors over the
moved vertices' coordinates are flat, index ``r · moved + i`` for coordinate ``r`` of moved
vertex ``i``.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def constraint_gradients(xyz_t, quads_t):
    """Return the planarity constraints of the quads ``quads_t`` (4, k) at ``xyz_t`` (3, n):
    their values (k,), gradients (3, 4 k) (corner ``j`` of quad ``f`` in column ``j k + f``),
    the edges ``a, b, c`` from corner 0 (3, 3, k) and the gradients' scale ``1 / |d1 × d2|``
    (k,) (1 where the diagonals are parallel)."""
    k = quads_t.shape[1]
    values = np.empty(k)
    grads = np.empty((3, 4 * k))
    edges = np.empty((3, 3, k))
    scale = np.empty(k)
    cross = np.empty((3, 3))
    for f in range(k):
        for r in range(3):
            origin = xyz_t[r, quads_t[0, f]]
            for j in range(3):
                edges[r, j, f] = xyz_t[r, quads_t[j + 1, f]] - origin
        # (b × c, c × a, a × b)_r = e[r+1, j+1] e[r+2, j+2] - e[r+2, j+1] e[r+1, j+2]
        for r in range(3):
            r1, r2 = (r + 1) % 3, (r + 2) % 3
            for j in range(3):
                j1, j2 = (j + 1) % 3, (j + 2) % 3
                cross[r, j] = (
                    edges[r1, j1, f] * edges[r2, j2, f] - edges[r2, j1, f] * edges[r1, j2, f]
                )
        volume = edges[0, 0, f] * cross[0, 0] + edges[1, 0, f] * cross[1, 0]
        volume = volume + edges[2, 0, f] * cross[2, 0]
        # |b × (c - a)| = |b × c + a × b|: the cross product of the diagonals
        d0, d1, d2 = cross[0, 0] + cross[0, 2], cross[1, 0] + cross[1, 2], cross[2, 0] + cross[2, 2]
        span = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        s = 1.0 / (span if span > 0 else 1.0)
        scale[f] = s
        values[f] = volume * s
        for r in range(3):
            g1, g2, g3 = cross[r, 0] * s, cross[r, 1] * s, cross[r, 2] * s
            grads[r, k + f], grads[r, 2 * k + f], grads[r, 3 * k + f] = g1, g2, g3
            grads[r, f] = -(g1 + g2 + g3)
    return values, grads, edges, scale


@njit(cache=True)
def linearise(
    values,
    grads,
    y_t,
    start_t,
    slot,
    vertex,
    active,
    row,
    left,
    right,
    inv_weight,
    entries,
    band_rows,
    band_cols,
    bandwidth,
):
    """Return the Gauss–Newton step's linear system: the gradients at the incidences (3, i),
    the right-hand side ``c(y) + J (start - y)`` (m,), the band (m, bandwidth + 1) of ``J W⁻¹
    Jᵀ`` scaled to a unit diagonal, ``band[j, w + i - j]`` its entry ``(i, j)`` by elimination
    position, the scale ``1 / sqrt(diag)`` (m,) by position, and whether every diagonal entry
    is positive (if not, the band is left unfilled).

    ``slot`` is each incidence's column of ``grads``, ``vertex`` its vertex and ``row`` its
    constraint among the ``active`` ones. ``entries`` is filled with the matrix's values at
    its pattern ``band_rows <= band_cols`` (positions; duplicates summed): the products
    ``g_left · g_right / w`` of the incidences ``left, right`` (``inv_weight`` their ``1 /
    w``), then a ridge on the diagonal. The sums and products are those of
    ``BandedPattern.factorise``.
    """
    n_inc = slot.size
    m = active.size
    g = np.empty((3, n_inc))
    gap = np.zeros(m)
    for t in range(n_inc):
        v = vertex[t]
        dot = 0.0
        for r in range(3):
            g[r, t] = grads[r, slot[t]]
            dot += g[r, t] * (start_t[r, v] - y_t[r, v])
        gap[row[t]] += dot
    rhs = np.empty(m)
    for p in range(m):
        rhs[p] = values[active[p]] + gap[p]
    on_diagonal = np.empty(n_inc)
    n_diagonal = 0
    for e in range(left.size):
        a, b = left[e], right[e]
        dot = 0.0
        for r in range(3):
            dot += g[r, a] * g[r, b]
        entries[e] = dot * inv_weight[e]
        if a == b:
            on_diagonal[n_diagonal] = entries[e]
            n_diagonal += 1
    # a small ridge keeps dependent or unmeetable constraints from blowing the step up
    entries[left.size :] = 1e-12 * (_pairwise_sum(on_diagonal, 0, n_diagonal) / m) + 1e-300
    diagonal = np.zeros(m)
    for e in range(entries.size):
        if band_rows[e] == band_cols[e]:
            diagonal[band_rows[e]] += entries[e]
    scale = np.empty(m)
    w = bandwidth
    band = np.zeros((m, w + 1))
    for p in range(m):
        if not diagonal[p] > 0:
            return g, rhs, band, scale, False
        scale[p] = 1.0 / np.sqrt(diagonal[p])
    for e in range(entries.size):
        i, j = band_rows[e], band_cols[e]
        band[j, w + i - j] += entries[e] * scale[i] * scale[j]
    return g, rhs, band, scale, True


@njit(cache=True)
def _block_sum(x, start, n):
    """The sum of ``x[start:start + n]``, ``n <= 128``, as numpy's reductions add: one by one
    below 8 terms, else in 8 running sums."""
    if n < 8:
        total = 0.0
        for i in range(start, start + n):
            total += x[i]
        return total
    r = x[start : start + 8].copy()
    end = start + n - n % 8
    for i in range(start + 8, end, 8):
        for j in range(8):
            r[j] += x[i + j]
    total = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    for i in range(end, start + n):
        total += x[i]
    return total


@njit(cache=True)
def _pairwise_sum(x, start, n):
    """The sum of ``x[start:start + n]`` as numpy's reductions add: :func:`_block_sum` up to
    128 terms, above that the sum of the two halves (the first a multiple of 8 terms),
    evaluated with a stack (numba cannot cache a recursive function)."""
    if n <= 128:
        return _block_sum(x, start, n)
    # entries (start, size, combine): combine 1 adds the two sums below it on the results
    todo = np.empty((64, 3), dtype=np.int64)
    results = np.empty(64)
    todo[0, 0], todo[0, 1], todo[0, 2] = start, n, 0
    pending, done = 1, 0
    while pending:
        pending -= 1
        first, size, combine = todo[pending, 0], todo[pending, 1], todo[pending, 2]
        if combine:
            done -= 1
            results[done - 1] += results[done]
        elif size <= 128:
            results[done] = _block_sum(x, first, size)
            done += 1
        else:
            half = size // 2
            half -= half % 8
            todo[pending, 2] = 1
            todo[pending + 1, 0], todo[pending + 1, 1], todo[pending + 1, 2] = (
                first + half,
                size - half,
                0,
            )
            todo[pending + 2, 0], todo[pending + 2, 1], todo[pending + 2, 2] = first, half, 0
            pending += 3
    return results[0]


@njit(cache=True)
def moves(g, lam, row, first, moved, start_t, y_t, inv_weight):
    """Return the Gauss–Newton iterate ``start - W⁻¹ Jᵀ λ`` on the ``moved`` vertices (3,
    moved), its step from ``y_t`` (3, moved) and that step's W-norm.

    The incidences come grouped by vertex, group ``i`` from ``first[i]`` on; each pushes by
    its gradient ``g`` times its constraint's multiplier ``lam[row]``, summed as numpy's
    ``add.reduceat`` sums (the first term plus the pairwise sum of the others).
    """
    nm = moved.size
    out = np.empty((3, nm))
    step = np.empty((3, nm))
    scaled = np.empty((3, nm))
    n_inc = row.size
    pushes = np.empty(n_inc)
    for r in range(3):
        for t in range(n_inc):
            pushes[t] = g[r, t] * lam[row[t]]
        for i in range(nm):
            begin = first[i]
            end = first[i + 1] if i + 1 < nm else n_inc
            if end - begin <= 8:
                # (inlined: a call per vertex costs more than its few additions)
                rest = 0.0
                for t in range(begin + 1, end):
                    rest += pushes[t]
            else:
                rest = _pairwise_sum(pushes, begin + 1, end - begin - 1)
            push = pushes[begin] + rest
            v = moved[i]
            out[r, i] = start_t[r, v] - push * inv_weight[i]
            step[r, i] = out[r, i] - y_t[r, v]
            scaled[r, i] = step[r, i] / inv_weight[i]
    size = np.sqrt(np.dot(step.reshape(-1), scaled.reshape(-1)))
    return out, step, size


@njit(cache=True)
def newton_start(mu, edges, g, by_row, position_by_row, unit, jacobian, inv, curvature, d0):
    """Return the pair vectors of the curvature (:func:`pair_vectors`), the residual ``r = M
    d0`` of the Newton correction's conjugate gradients, ``u = W⁻¹ r`` and ``J u`` (the
    right-hand side of the solve that projects ``r``); fill the values of the Jacobian's CSR
    arrays ``(indptr, indices, data)``: the gradients ``g`` of the incidences ``by_row`` (in
    row order), three coordinates each, times the ``unit`` scale of their rows' elimination
    positions. ``curvature`` is the layout ``(quads_t, where)`` of
    :func:`curvature_product`.
    """
    values = jacobian[2]
    for t in range(by_row.size):
        s = unit[position_by_row[t]]
        for r in range(3):
            values[3 * t + r] = g[r, by_row[t]] * s
    pairs = pair_vectors(mu, edges)
    residual = curvature_product(pairs, curvature, d0)
    u = np.empty(residual.size)
    return pairs, residual, u, _project_in(jacobian, inv, residual, u)


@njit(cache=True)
def pair_vectors(mu, edges):
    """Return the pair vectors ``μ_q w`` (6, 3, k) of the quads' curvature blocks from their
    ``edges`` (3, 3, k) ``a, b, c``: ``b - c, c - a, a - b, -c, b, -a`` for the corner pairs
    ``(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)``."""
    k = mu.size
    pairs = np.empty((6, 3, k))
    for r in range(3):
        for f in range(k):
            a, b, c, m = edges[r, 0, f], edges[r, 1, f], edges[r, 2, f], mu[f]
            pairs[0, r, f] = (b - c) * m
            pairs[1, r, f] = (c - a) * m
            pairs[2, r, f] = (a - b) * m
            pairs[3, r, f] = -c * m
            pairs[4, r, f] = b * m
            pairs[5, r, f] = -a * m
    return pairs


@njit(cache=True)
def curvature_product(pairs, curvature, x):
    """Return ``M x``, ``M = Σ_q μ_q ∇²det_q`` on the moved vertices' coordinates, from the
    quads' ``pairs`` (:func:`pair_vectors`).

    ``curvature`` is ``(quads_t, where)``: the quads (4, k) and each vertex's moved index (-1
    if held). Block ``(u, v)`` of a quad is the cross-product matrix of ``w_uv`` (``w_vu =
    -w_uv``), so corner ``u`` gets ``Σ_v w_uv × x_v``; each row adds its quads' terms quad
    by quad, corner ``v`` by corner and the two terms of a cross product one by one, in the
    order of a CSR product over the incidences grouped by vertex (the order of the
    planarisation's earlier CSR layout, whose results these reproduce bit for bit).
    """
    quads_t, where = curvature
    k = quads_t.shape[1]
    nm = x.size // 3
    out = np.zeros(x.size)
    corner = np.empty(4, dtype=np.int64)
    for f in range(k):
        for u in range(4):
            corner[u] = where[quads_t[u, f]]
        for u in range(4):
            i = corner[u]
            if i < 0:
                continue
            t0, t1, t2 = out[i], out[nm + i], out[2 * nm + i]
            for v in range(4):
                j = corner[v]
                if v == u or j < 0:
                    continue
                # pairs (0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3) in turn
                low, high = min(u, v), max(u, v)
                q = low * (5 - low) // 2 + high - 1
                wx, wy, wz = pairs[q, 0, f], pairs[q, 1, f], pairs[q, 2, f]
                if v < u:
                    wx, wy, wz = -wx, -wy, -wz
                px, py, pz = x[j], x[nm + j], x[2 * nm + j]
                t0 += -wz * py
                t0 += wy * pz
                t1 += wz * px
                t1 += -wx * pz
                t2 += -wy * px
                t2 += wx * py
            out[i], out[nm + i], out[2 * nm + i] = t0, t1, t2
    return out


@njit(cache=True)
def _product(matrix, x):
    """The product of the CSR matrix ``(indptr, indices, data)`` with ``x``, row sums in
    entry order."""
    indptr, indices, data = matrix
    rows = indptr.size - 1
    out = np.empty(rows)
    for i in range(rows):
        total = 0.0
        for e in range(indptr[i], indptr[i + 1]):
            total += data[e] * x[indices[e]]
        out[i] = total
    return out


@njit(cache=True)
def _project_in(jacobian, inv, r, u):
    """``u = W⁻¹ r`` and return ``J u``, the right-hand side of the projection's solve."""
    for i in range(r.size):
        u[i] = r[i] * inv[i]
    return _product(jacobian, u)


@njit(cache=True)
def cg_step(pairs, curvature, weight, inv, jacobian, e, p, r, u, rz, radius2):
    """Advance the projected conjugate gradients by one step along ``p``: update ``e`` and the
    residual ``r`` and return 0 and ``J W⁻¹ r`` (with ``u = W⁻¹ r``) for the projection of
    the new residual; or return 1 (and ``e`` unchanged) if ``p`` has non-positive
    curvature or the step leaves the trust region ``|e|_W² <= radius2``.

    ``pairs`` and ``curvature`` give the curvature (see :func:`curvature_product`),
    ``jacobian`` is the CSR arrays ``(indptr, indices, data)``.
    """
    hp = curvature_product(pairs, curvature, p)
    for i in range(hp.size):
        hp[i] += weight[i] * p[i]
    along = np.dot(p, hp)
    if not along > 0:
        return 1, hp
    alpha = rz / along
    step = np.empty(e.size)
    weighted = np.empty(e.size)
    for i in range(e.size):
        step[i] = e[i] + alpha * p[i]
        weighted[i] = weight[i] * step[i]
    if np.dot(step, weighted) > radius2:
        return 1, hp
    e[:] = step
    for i in range(r.size):
        r[i] += alpha * hp[i]
    return 0, _project_in(jacobian, inv, r, u)


@njit(cache=True)
def cg_direction(jacobian, inv, u, t, r, p, rz):
    """Finish the projection ``z`` of the residual ``r`` in ``u``, subtracting ``W⁻¹ Jᵀ t``
    (``t = (J W⁻¹ Jᵀ)⁻¹ J u``), turn the direction ``p`` to ``(r·z / rz) p - z`` and return
    ``r·z`` (with ``p`` 0, the first direction ``-z``)."""
    indptr, indices, data = jacobian
    back = np.zeros(u.size)
    for q in range(indptr.size - 1):
        for e in range(indptr[q], indptr[q + 1]):
            back[indices[e]] += data[e] * t[q]
    for i in range(u.size):
        u[i] -= back[i] * inv[i]
    rz_next = np.dot(r, u)
    ratio = rz_next / rz
    for i in range(p.size):
        p[i] = p[i] * ratio - u[i]
    return rz_next
