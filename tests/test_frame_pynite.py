"""Frame solver against PyNiteFEA, an independent FE program, on small 3D frames.

PyNite's vertical axis is Y, ours is Z, so models are handed over through the rotation
``Q: (x, y, z) -> (x, z, -y)``. Under it PyNite's member axes (local y from its vertical, or
−X for vertical members; local z = x × y) map to ours as ``y_pn = z`` and ``z_pn = −y``, so
PyNite's ``Iy``/``Iz`` are our ``Iz``/``Iy``. The case with ``Iy ≠ Iz`` checks that mapping.

Geometric stiffness: PyNite's ``analyze_PDelta`` solves once with ``Member3D.kg`` evaluated at the
first-order axial forces ``P = EA/L·(d₆ − d₀)``; ours with ``update_axial=False`` solves the same
system (same ``kg``), so they must agree. With ``update_axial=True`` ours iterates ``N``; that
solution is checked against PyNite's element matrices at our converged ``N``.
"""

from __future__ import annotations

import numpy as np
import pytest

pynite = pytest.importorskip(
    "Pynite", reason="PyNiteFEA is not installed (test dependency: pip install 'PyNiteFEA>=1.0')"
)

from grammar_evo.mechanics import (  # noqa: E402
    CHS_114_3X4,
    CHS_457_2X6_3,
    STEEL_S235,
    FrameModel,
    analyse,
    assemble,
    circular_hollow_section,
    point_load,
    support_mask,
    surface_load,
)
from grammar_evo.mechanics.elements import (  # noqa: E402
    local_axes,
    local_geometric_stiffness,
    to_global,
)

Q = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
Q12 = np.kron(np.eye(4), Q)
RTOL = 1e-6


def to_pynite(model: FrameModel, loads: np.ndarray):
    fe = pynite.FEModel3D()
    for i, (x, y, z) in enumerate(model.nodes @ Q.T):
        fe.add_node(f"N{i}", float(x), float(y), float(z))
    for e, (i, j) in enumerate(model.elements):
        fe.add_material(f"M{e}", float(model.E[e]), float(model.G[e]), 0.3, 7850.0)
        fe.add_section(
            f"S{e}", float(model.A[e]), float(model.Iz[e]), float(model.Iy[e]), float(model.J[e])
        )
        fe.add_member(f"E{e}", f"N{i}", f"N{j}", f"M{e}", f"S{e}")
    for i, s in enumerate(model.supports):
        if s.any():
            # PyNite DX, DY, DZ, RX, RY, RZ are our x, z, (−)y components
            fe.def_support(f"N{i}", *(bool(s[d]) for d in (0, 2, 1, 3, 5, 4)))
    for c, case in enumerate(loads):
        for i in np.flatnonzero(np.any(case != 0.0, axis=1)):
            values = np.concatenate([Q @ case[i, :3], Q @ case[i, 3:]])
            for name, value in zip(("FX", "FY", "FZ", "MX", "MY", "MZ"), values, strict=True):
                if value != 0.0:
                    fe.add_node_load(f"N{i}", name, float(value), case=f"C{c}")
        fe.add_load_combo(f"L{c}", {f"C{c}": 1.0})
    return fe


def pynite_displacements(fe, model: FrameModel, n_cases: int) -> np.ndarray:
    out = np.zeros((n_cases, model.n_nodes, 6))
    for c in range(n_cases):
        for i in range(model.n_nodes):
            node = fe.nodes[f"N{i}"]
            d = np.array([node.DX[f"L{c}"], node.DY[f"L{c}"], node.DZ[f"L{c}"]])
            r = np.array([node.RX[f"L{c}"], node.RY[f"L{c}"], node.RZ[f"L{c}"]])
            out[c, i] = np.concatenate([Q.T @ d, Q.T @ r])
    return out


def assert_same_response(ours, theirs: np.ndarray, loads: np.ndarray) -> None:
    for c in range(loads.shape[0]):
        for part in (slice(0, 3), slice(3, 6)):
            scale = np.abs(theirs[c, :, part]).max()
            np.testing.assert_allclose(
                ours.displacements[c, :, part], theirs[c, :, part], rtol=RTOL, atol=RTOL * scale
            )
        energy = 0.5 * np.sum(loads[c] * theirs[c])
        assert ours.strain_energy[c] == pytest.approx(energy, rel=RTOL)


def portal_frame():
    """Two fixed-base portals 6 m × 4 m, 5 m apart, tied by beams: a sway frame."""
    nodes = np.array(
        [
            [0, 0, 0],
            [6, 0, 0],
            [0, 5, 0],
            [6, 5, 0],
            [0, 0, 4],
            [6, 0, 4],
            [0, 5, 4],
            [6, 5, 4],
            [3, 0, 4.5],
        ],
        dtype=float,
    )
    elements = np.array([[0, 4], [1, 5], [2, 6], [3, 7], [4, 8], [8, 5], [6, 7], [4, 6], [5, 7]])
    beam = circular_hollow_section(0.2191, 0.008)
    model = FrameModel.from_sections(
        nodes,
        elements,
        support_mask(9, fixed=[0, 1, 2, 3]),
        [CHS_114_3X4, beam],
        np.array([0] * 4 + [1] * 5),
    )
    gravity = np.zeros((9, 6))
    gravity[4:8, 2] = -60e3
    gravity[8, 2] = -20e3
    wind = gravity.copy()
    wind[[4, 6], 0] = 4e3
    wind[[4, 5], 1] = 2e3
    sideways = gravity + point_load(9, 7, (0, -3e3, 0), (1e3, 0, 2e3))
    return model, np.stack([wind, sideways])


def space_frame():
    """A two-storey braced tower with rigid joints, pinned at its base."""
    square = np.array([[0, 0], [3, 0], [3, 3], [0, 3]], dtype=float)
    nodes = np.vstack([np.column_stack([square, np.full(4, h)]) for h in (0.0, 3.0, 6.0)])
    elements = []
    for level in range(2):
        lo, hi = 4 * level, 4 * level + 4
        for k in range(4):
            elements += [[lo + k, hi + k], [hi + k, hi + (k + 1) % 4], [lo + k, hi + (k + 1) % 4]]
    elements += [[8, 10]]
    model = FrameModel.from_sections(
        nodes,
        np.array(elements),
        support_mask(12, pinned=[0, 1, 2, 3]),
        [CHS_114_3X4],
        np.zeros(len(elements), dtype=np.int64),
    )
    top = np.zeros((12, 6))
    top[8:, 2] = -150e3
    lateral = top.copy()
    lateral[8, :3] += (20e3, 10e3, 0)
    twist = top + point_load(12, 10, (0, 0, 0), (0, 0, 30e3))
    return model, np.stack([lateral, twist])


def gridshell():
    """A 4 × 4 doubly curved grid of rigid-jointed tubes pinned at its corners."""
    n, span, rise = 5, 8.0, 1.6
    s = np.linspace(0, span, n)
    x, y = np.meshgrid(s, s, indexing="ij")
    z = rise * (1 - (2 * x / span - 1) ** 2) * (1 - (2 * y / span - 1) ** 2)
    nodes = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    ids = np.arange(n * n).reshape(n, n)
    elements = np.vstack(
        [
            np.column_stack([ids[:-1].ravel(), ids[1:].ravel()]),
            np.column_stack([ids[:, :-1].ravel(), ids[:, 1:].ravel()]),
        ]
    )
    edge = np.zeros((n, n), dtype=bool)
    edge[[0, -1], :] = edge[:, [0, -1]] = True
    edge = edge.ravel()
    section = (edge[elements[:, 0]] & edge[elements[:, 1]]).astype(np.int64)
    corners = [ids[0, 0], ids[0, -1], ids[-1, 0], ids[-1, -1]]
    model = FrameModel.from_sections(
        nodes, elements, support_mask(n * n, pinned=corners), [CHS_114_3X4, CHS_457_2X6_3], section
    )
    h = span / (n - 1)
    w = np.ones(n)
    w[[0, -1]] = 0.5
    areas = (h * h * np.outer(w, w)).ravel()
    snow = surface_load(areas, 40e3)
    return model, np.stack([snow, snow + point_load(n * n, ids[1, 2], (0, 0, -300e3))])


def skew_frame():
    """Members in every orientation class, with ``Iy ≠ Iz``: vertical up and down, horizontal
    along X and skew, sloped up and down."""
    nodes = np.array(
        [[0, 0, 0], [0, 0, 3], [4, 0, 3], [4, 3, 3.0], [7, 5, 1.0], [2, 4, 5], [2, 4, 0]],
        dtype=float,
    )
    elements = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [1, 5], [5, 3], [5, 6]])
    model = FrameModel(
        nodes,
        elements,
        support_mask(7, fixed=[0, 4], pinned=[6]),
        E=STEEL_S235.E,
        G=STEEL_S235.G,
        A=6e-3,
        Iy=np.array([3e-5, 2e-5, 4e-5, 1e-5, 2.5e-5, 3e-5, 2e-5]),
        Iz=np.array([1e-5, 5e-6, 1e-5, 4e-5, 1e-5, 6e-6, 8e-6]),
        J=2e-5,
    )
    a = np.zeros((7, 6))
    a[1] = (5e3, -2e3, -80e3, 1e3, 0, 0)
    a[2] = (0, 4e3, -60e3, 0, 2e3, 0)
    a[3] = (-3e3, 0, -70e3, 0, 0, 1.5e3)
    a[5] = (2e3, 2e3, -50e3, 0, -1e3, 1e3)
    b = a * np.array([1, -1, 0.5, 1, 1, -1])
    return model, np.stack([a, b])


MODELS = {
    "portal frame": portal_frame,
    "space frame": space_frame,
    "gridshell": gridshell,
    "skew frame (Iy != Iz)": skew_frame,
}


@pytest.mark.parametrize("build", MODELS.values(), ids=MODELS.keys())
def test_linear_matches_pynite(build):
    model, loads = build()
    fe = to_pynite(model, loads)
    fe.analyze_linear()
    theirs = pynite_displacements(fe, model, len(loads))
    assert_same_response(analyse(model, loads), theirs, loads)


@pytest.mark.parametrize("build", MODELS.values(), ids=MODELS.keys())
def test_second_order_matches_pynite_p_delta(build):
    model, loads = build()
    fe = to_pynite(model, loads)
    fe.analyze_PDelta()
    theirs = pynite_displacements(fe, model, len(loads))
    ours = analyse(model, loads, second_order=True, tol=1e-12, max_iter=200, update_axial=False)
    assert ours.converged.all()
    assert_same_response(ours, theirs, loads)
    # the models are loaded so that P-Delta matters well beyond the tolerance
    first = analyse(model, loads)
    change = np.abs(ours.displacements - first.displacements).max(axis=(1, 2))
    assert np.all(change > 1e3 * RTOL * np.abs(first.displacements).max(axis=(1, 2)))


def pynite_member_matrices(model: FrameModel, forces: np.ndarray | None = None):
    """PyNite's global elastic (and geometric, at ``forces``) member matrices in our axes."""
    fe = to_pynite(model, np.zeros((0, model.n_nodes, 6)))
    members = [fe.members[f"E{e}"] for e in range(model.n_elements)]
    ke = np.array([Q12.T @ m.Ke() @ Q12 for m in members])
    if forces is None:
        return ke
    kg = np.array([Q12.T @ m.Kg(float(p)) @ Q12 for m, p in zip(members, forces, strict=True)])
    return ke, kg


@pytest.mark.parametrize("build", MODELS.values(), ids=MODELS.keys())
def test_element_matrices_match_pynite(build):
    model, _ = build()
    forces = np.linspace(-2e5, 1e5, model.n_elements)
    ke, kg = pynite_member_matrices(model, forces)
    scale = np.abs(ke).max(axis=(1, 2))[:, None, None]
    assembly = assemble(model)
    np.testing.assert_allclose(assembly.element_stiffness / scale, ke / scale, rtol=0, atol=1e-12)
    dense = np.zeros((6 * model.n_nodes, 6 * model.n_nodes))
    for e, d in enumerate((6 * model.elements[:, :, None] + np.arange(6)).reshape(-1, 12)):
        dense[np.ix_(d, d)] += ke[e]
    free = ~model.supports.ravel()
    np.testing.assert_allclose(
        assembly.stiffness.toarray(),
        dense[np.ix_(free, free)],
        rtol=0,
        atol=1e-12 * np.abs(dense).max(),
    )
    lengths, rotations = local_axes(
        model.nodes[model.elements[:, 0]], model.nodes[model.elements[:, 1]]
    )
    ours = forces[:, None, None] * to_global(
        local_geometric_stiffness(model.A, model.Iy, model.Iz, lengths), rotations
    )
    np.testing.assert_allclose(ours, kg, rtol=0, atol=1e-12 * np.abs(kg).max())


@pytest.mark.parametrize(
    "build", [gridshell, portal_frame, skew_frame], ids=["gridshell", "portal frame", "skew frame"]
)
def test_iterated_axial_forces_solve_pynites_equations(build):
    model, loads = build()
    ours = analyse(model, loads, second_order=True, tol=1e-12, max_iter=200)
    assert ours.converged.all()
    once = analyse(model, loads, second_order=True, tol=1e-12, max_iter=200, update_axial=False)
    free = ~model.supports.ravel()
    dofs = (6 * model.elements[:, :, None] + np.arange(6)).reshape(-1, 12)
    for c in range(len(loads)):
        ke, kg = pynite_member_matrices(model, ours.axial_forces[c])
        k = np.zeros((6 * model.n_nodes, 6 * model.n_nodes))
        for e, d in enumerate(dofs):
            k[np.ix_(d, d)] += ke[e] + kg[e]
        u = np.zeros(6 * model.n_nodes)
        u[free] = np.linalg.solve(k[np.ix_(free, free)], loads[c].ravel()[free])
        u = u.reshape(-1, 6)
        for part in (slice(0, 3), slice(3, 6)):
            scale = np.abs(u[:, part]).max()
            np.testing.assert_allclose(
                ours.displacements[c, :, part], u[:, part], rtol=1e-8, atol=1e-8 * scale
            )
        # iterating N is a real (if small) correction to PyNite's single step
        assert not np.allclose(
            ours.displacements[c], once.displacements[c], rtol=1e-7, atol=1e-7 * np.abs(u).max()
        )
