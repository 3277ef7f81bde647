"""Frame solver against closed-form beam theory, plus input validation and failure modes."""

from __future__ import annotations

import dataclasses
import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.linalg import spsolve

from grammar_evo.errors import GrammarEvoError
from grammar_evo.mechanics import (
    CHS_114_3X4,
    CHS_457_2X6_3,
    STEEL_S235,
    AnalysisError,
    FrameModel,
    FrameModelError,
    Section,
    analyse,
    assemble,
    circular_hollow_section,
    point_load,
    support_mask,
    surface_load,
)

E, G = STEEL_S235.E, STEEL_S235.G
# a section with distinct bending stiffnesses to tell the two local planes apart
RECT = Section(A=4e-3, Iy=8e-6, Iz=2e-6, J=5e-6)
X, Y, Z = np.eye(3)


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def documented_axes(direction) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local axes as the solver documents them: z from global Z (X for vertical bars)."""
    x = unit(direction)
    ref = X if np.hypot(x[0], x[1]) < 1e-9 else Z
    z = unit(ref - (ref @ x) * x)
    return x, np.cross(z, x), z


def straight_bar(
    direction,
    length: float,
    n_el: int,
    section: Section = RECT,
    supports: np.ndarray | None = None,
    origin=(0.3, -0.2, 1.0),
) -> FrameModel:
    nodes = np.asarray(origin) + np.outer(np.linspace(0.0, length, n_el + 1), unit(direction))
    elements = np.column_stack([np.arange(n_el), np.arange(1, n_el + 1)])
    if supports is None:
        supports = support_mask(n_el + 1, fixed=[0])
    return FrameModel(
        nodes, elements, supports, E=E, G=G, A=section.A, Iy=section.Iy, Iz=section.Iz, J=section.J
    )


DIRECTIONS = {
    "along X": (1, 0, 0),
    "skew": (1.0, 2.0, 0.5),
    "sloped down": (-0.4, 0.3, -1.0),
    "vertical": (0, 0, 1),
}


class TestSections:
    def test_circular_hollow_section_against_steel_tables(self):
        # EN 10210 tables: 114.3 × 4.0: A = 13.9 cm², I = 211 cm⁴; 457 × 6.3: 89.2 cm², 22 700 cm⁴
        assert pytest.approx(13.9e-4, rel=3e-3) == CHS_114_3X4.A
        assert CHS_114_3X4.Iy == pytest.approx(211e-8, rel=3e-3)
        assert pytest.approx(89.2e-4, rel=3e-3) == CHS_457_2X6_3.A
        assert CHS_457_2X6_3.Iy == pytest.approx(22700e-8, rel=5e-3)

    def test_tube_constants_are_consistent(self):
        s = circular_hollow_section(0.2, 0.01)
        assert s.Iy == s.Iz
        assert pytest.approx(2 * s.Iy, rel=1e-15) == s.J
        solid = circular_hollow_section(0.1, 0.05)
        assert pytest.approx(math.pi * 0.1**2 / 4) == solid.A
        assert solid.Iy == pytest.approx(math.pi * 0.1**4 / 64)

    def test_invalid_sections_and_immutability(self):
        with pytest.raises(ValueError, match="t <= D/2"):
            circular_hollow_section(0.1, 0.06)
        with pytest.raises(ValueError, match="Iy"):
            Section(A=1.0, Iy=-1.0, Iz=1.0, J=1.0)
        with pytest.raises(dataclasses.FrozenInstanceError):
            CHS_114_3X4.A = 1.0  # type: ignore[misc]
        assert STEEL_S235.E == 210e9 and STEEL_S235.G == 81e9


class TestLinear:
    @pytest.mark.parametrize("direction", DIRECTIONS.values(), ids=DIRECTIONS.keys())
    @pytest.mark.parametrize("plane", ["local y", "local z"])
    def test_cantilever_tip_deflection_and_rotation(self, direction, plane):
        length, load = 2.7, 1.5e3
        model = straight_bar(direction, length, n_el=4)
        x, y, z = documented_axes(direction)
        if plane == "local y":
            push, inertia, rotation_axis = y, RECT.Iz, z
        else:
            push, inertia, rotation_axis = z, RECT.Iy, -y
        result = analyse(model, point_load(5, 4, load * push))
        tip = result.displacements[0, -1]
        deflection = load * length**3 / (3 * E * inertia)
        rotation = load * length**2 / (2 * E * inertia)
        np.testing.assert_allclose(tip[:3], deflection * push, atol=1e-12 * deflection)
        np.testing.assert_allclose(tip[3:], rotation * rotation_axis, atol=1e-12 * rotation)
        assert result.strain_energy[0] == pytest.approx(0.5 * load * deflection, rel=1e-10)
        assert result.iterations[0] == 0 and result.converged[0]

    @pytest.mark.parametrize("direction", DIRECTIONS.values(), ids=DIRECTIONS.keys())
    def test_axial_bar(self, direction):
        length, load = 3.2, -40e3
        model = straight_bar(direction, length, n_el=3, section=CHS_114_3X4)
        result = analyse(model, point_load(4, 3, load * unit(direction)))
        elongation = load * length / (E * CHS_114_3X4.A)
        np.testing.assert_allclose(
            result.displacements[0, -1, :3],
            elongation * unit(direction),
            atol=1e-12 * abs(elongation),
        )
        np.testing.assert_allclose(result.axial_forces[0], load, rtol=1e-10)
        assert result.strain_energy[0] == pytest.approx(0.5 * load * elongation, rel=1e-10)

    @pytest.mark.parametrize("direction", DIRECTIONS.values(), ids=DIRECTIONS.keys())
    def test_torsion(self, direction):
        length, torque = 1.8, 2.5e3
        model = straight_bar(direction, length, n_el=2)
        result = analyse(model, point_load(3, 2, (0, 0, 0), torque * unit(direction)))
        twist = torque * length / (G * RECT.J)
        np.testing.assert_allclose(
            result.displacements[0, -1, 3:], twist * unit(direction), atol=1e-12 * twist
        )
        np.testing.assert_allclose(result.displacements[0, -1, :3], 0.0, atol=1e-15)
        assert result.strain_energy[0] == pytest.approx(0.5 * torque * twist, rel=1e-10)

    @staticmethod
    def simply_supported(n_el: int, direction=(2.0, -1.0, 0.0)) -> FrameModel:
        supports = np.zeros((n_el + 1, 6), dtype=bool)
        supports[0, :4] = True  # pinned, torsion restrained
        supports[-1, 1:3] = True  # roller: uy, uz
        if np.isclose(unit(direction)[1], 0.0):
            supports[-1, 1:3] = False
            supports[-1, [0, 2]] = True
        return straight_bar(direction, 6.0, n_el, supports=supports, origin=(0, 0, 0))

    def test_simply_supported_central_point_load(self):
        length, load, n_el = 6.0, 10e3, 8
        model = self.simply_supported(n_el)
        result = analyse(model, point_load(n_el + 1, n_el // 2, (0, 0, -load)))
        deflection = load * length**3 / (48 * E * RECT.Iy)
        assert result.displacements[0, n_el // 2, 2] == pytest.approx(-deflection, rel=1e-10)
        assert result.strain_energy[0] == pytest.approx(0.5 * load * deflection, rel=1e-10)

    def test_simply_supported_lumped_uniform_load(self):
        length, w, n_el = 6.0, 3e3, 40
        h = length / n_el
        model = self.simply_supported(n_el)
        tributary = np.full(n_el + 1, h)
        tributary[[0, -1]] = h / 2
        loads = surface_load(tributary, w)  # a line load: "area" per metre of beam
        result = analyse(model, loads)
        mid = result.displacements[0, n_el // 2, 2]
        # exact for the lumped loads: superpose P·b·x(L² − b² − x²)/(6LEI) at x = L/2
        a = h * np.arange(1, n_el)
        b = length - a
        x = length / 2
        near = np.minimum(a, b)
        exact = np.sum(w * h * near * x * (length**2 - near**2 - x**2) / (6 * length * E * RECT.Iy))
        assert mid == pytest.approx(-exact, rel=1e-10)
        # and it converges to the distributed-load value 5wL⁴/(384EI)
        assert mid == pytest.approx(-5 * w * length**4 / (384 * E * RECT.Iy), rel=1e-3)
        work = np.sum(loads[:, 2] * result.displacements[0, :, 2])
        assert result.strain_energy[0] == pytest.approx(0.5 * work, rel=1e-12)

    def test_load_cases_are_independent_and_superpose(self):
        model = straight_bar((1, 1, 1), 2.0, 3)
        a = point_load(4, 3, (1e3, -2e3, 5e2), (10.0, 0, 0))
        b = point_load(4, 2, (0, 0, 3e3))
        together = analyse(model, np.stack([a, b, a + b]))
        alone = analyse(model, b)
        np.testing.assert_allclose(together.displacements[1], alone.displacements[0], rtol=1e-13)
        np.testing.assert_allclose(
            together.displacements[2],
            together.displacements[0] + together.displacements[1],
            rtol=1e-10,
            atol=1e-16,
        )

    def test_loads_on_fixed_dofs_and_zero_loads_do_nothing(self):
        model = straight_bar((1, 0, 0), 2.0, 2)
        result = analyse(
            model, np.stack([point_load(3, 0, (5e3, 1e3, 0)), np.zeros((3, 6))]), second_order=True
        )
        np.testing.assert_array_equal(result.displacements, 0.0)
        np.testing.assert_array_equal(result.strain_energy, 0.0)
        assert result.converged.all()


def column(n_el: int = 20, length: float = 4.0, section: Section = RECT) -> FrameModel:
    return straight_bar((0, 0, 1), length, n_el, section=section, origin=(0, 0, 0))


class TestSecondOrder:
    @pytest.mark.parametrize("update_axial", [True, False])
    @pytest.mark.parametrize("ratio", [0.3, 0.7, 0.95])
    @pytest.mark.parametrize("plane", ["X", "Y"])
    def test_cantilever_column_amplification(self, ratio, plane, update_axial):
        length, n_el = 4.0, 20
        # vertical bar: local z = global X, local y = −Y, so pushing along X bends about Iy
        inertia = RECT.Iy if plane == "X" else RECT.Iz
        critical = math.pi**2 * E * inertia / (4 * length**2)
        axial = ratio * critical
        lateral = 1e-3 * axial
        push = X if plane == "X" else Y
        loads = point_load(n_el + 1, n_el, lateral * push - axial * Z)
        result = analyse(
            column(n_el, length),
            loads,
            second_order=True,
            tol=1e-12,
            max_iter=500,
            update_axial=update_axial,
        )
        k = math.sqrt(axial / (E * inertia))
        exact = lateral / (k**3 * E * inertia) * (math.tan(k * length) - k * length)
        tip = result.displacements[0, -1, :3] @ push
        # 20 cubic elements: discretisation error ~1e-6 even at 95 % of the Euler load
        assert tip == pytest.approx(exact, rel=1e-5)
        assert result.converged[0]
        # equilibrium fixes the column's axial force at −P
        np.testing.assert_allclose(result.axial_forces[0], -axial, rtol=1e-9)

    def test_tension_stiffens(self):
        n_el, length = 10, 4.0
        loads = point_load(n_el + 1, n_el, (500.0, 0, 200e3))
        first = analyse(column(n_el, length), loads)
        second = analyse(column(n_el, length), loads, second_order=True)
        assert 0 < second.displacements[0, -1, 0] < 0.9 * first.displacements[0, -1, 0]
        assert second.strain_energy[0] < first.strain_energy[0]

    def test_above_euler_load_raises(self):
        n_el, length = 20, 4.0
        critical = math.pi**2 * E * RECT.Iz / (4 * length**2)  # weaker plane
        loads = point_load(n_el + 1, n_el, (0, 1e-3 * critical, -1.05 * critical))
        assert analyse(column(n_el, length), loads).converged[0]  # first order is fine
        with pytest.raises(AnalysisError, match="above the buckling load") as info:
            analyse(column(n_el, length), loads, second_order=True)
        assert isinstance(info.value, GrammarEvoError)
        assert "diverged after" in info.value.reason

    def test_iteration_cap_returns_unconverged_instead_of_hanging(self):
        n_el, length = 20, 4.0
        critical = math.pi**2 * E * RECT.Iz / (4 * length**2)
        loads = point_load(n_el + 1, n_el, (0, 1e-3 * critical, -0.99 * critical))
        result = analyse(column(n_el, length), loads, second_order=True, max_iter=3)
        assert result.iterations[0] == 3
        assert not result.converged[0]

    def test_energy_is_half_load_times_second_order_displacement(self):
        n_el = 10
        loads = point_load(n_el + 1, n_el, (2e3, 1e3, -60e3), (0, 0, 1e3))
        result = analyse(column(n_el), loads, second_order=True)
        work = np.sum(loads * result.displacements[0])
        assert result.strain_energy[0] == pytest.approx(0.5 * work, rel=1e-12)

    def test_deterministic(self):
        n_el = 10
        loads = np.stack(
            [point_load(n_el + 1, n_el, (2e3, 1e3, -60e3)), point_load(n_el + 1, 5, (0, 3e3, 0))]
        )
        a = analyse(column(n_el), loads, second_order=True)
        b = analyse(column(n_el), loads.copy(), second_order=True)
        for field in dataclasses.fields(a):
            np.testing.assert_array_equal(getattr(a, field.name), getattr(b, field.name))


class TestMechanisms:
    def test_unsupported_structure(self):
        model = straight_bar((1, 2, 3), 2.0, 3, supports=np.zeros((4, 6), dtype=bool))
        with pytest.raises(AnalysisError, match="mechanism: stiffness matrix is singular"):
            analyse(model, point_load(4, 3, (0, 0, -1e3)))

    def test_free_torsional_rotation_of_a_skew_bar(self):
        # translations pinned at both ends: the bar can still spin about its own axis
        model = straight_bar((1.0, 2.0, 0.7), 3.0, 4, supports=support_mask(5, pinned=[0, 4]))
        with pytest.raises(AnalysisError, match="mechanism"):
            analyse(model, point_load(5, 2, (0, 0, -1e3)), second_order=True)

    def test_hinged_chain_in_a_plane(self):
        # two collinear bars pinned at the outer ends: the middle node can rotate the whole
        # chain about the line through the supports
        nodes = np.array([[0, 0, 0], [1.0, 0.5, 0.2], [2.0, 1.0, 0.4]])
        model = FrameModel(
            nodes,
            [[0, 1], [1, 2]],
            support_mask(3, pinned=[0, 2]),
            E=E,
            G=G,
            A=RECT.A,
            Iy=RECT.Iy,
            Iz=RECT.Iz,
            J=RECT.J,
        )
        with pytest.raises(AnalysisError, match="mechanism"):
            analyse(model, point_load(3, 1, (0, 0, -1e3)))

    def test_node_without_elements_names_the_node(self):
        nodes = np.array([[0, 0, 0], [1.0, 0, 0], [5.0, 5.0, 5.0]])
        model = FrameModel(
            nodes,
            [[0, 1]],
            support_mask(3, fixed=[0]),
            E=E,
            G=G,
            A=RECT.A,
            Iy=RECT.Iy,
            Iz=RECT.Iz,
            J=RECT.J,
        )
        with pytest.raises(AnalysisError, match="node 2"):
            analyse(model, point_load(3, 1, (0, 0, -1e3)))


@st.composite
def chain_frames(draw):
    """Up to three straight chains of bars, each fixed at one of its nodes or at none, a
    chain's first node optionally the last node of the previous one; nodes shuffled."""
    nodes, elements, fixed = [], [], []
    for k in range(draw(st.integers(1, 3))):
        n_el = draw(st.integers(1, 3))
        direction = unit(draw(st.sampled_from(list(DIRECTIONS.values()))))
        glued = bool(k) and draw(st.booleans())
        start = nodes[-1] if glued else np.array([0.0, 4.0 * k, 0.0])
        first = len(nodes) - 1 if glued else len(nodes)
        fresh = start + np.outer(np.arange(n_el + 1), direction)
        nodes.extend(fresh[1:] if glued else fresh)
        chain = [first, *range(first + 1, first + n_el + 1)]
        elements.extend(zip(chain[:-1], chain[1:], strict=True))
        if draw(st.booleans()):
            fixed.append(draw(st.sampled_from(chain)))
    n = len(nodes)
    relabel = np.array(draw(st.permutations(range(n))), dtype=np.int64)
    xyz = np.empty((n, 3))
    xyz[relabel] = np.array(nodes)
    return FrameModel(
        xyz,
        relabel[np.array(elements)],
        support_mask(n, fixed=relabel[fixed].tolist()),
        E=E,
        G=G,
        A=RECT.A,
        Iy=RECT.Iy,
        Iz=RECT.Iz,
        J=RECT.J,
    )


class TestUnsupportedParts:
    def test_a_floating_bar_beside_a_cantilever_is_named(self):
        # nodes 0, 2, 4: a cantilever fixed at node 0; nodes 1, 3: a bar that nothing holds
        nodes = np.array([[0, 0, 0], [0, 2, 0], [1, 0, 0], [1, 2, 0], [2, 0, 0.0]])
        model = FrameModel(
            nodes,
            [[0, 2], [2, 4], [1, 3]],
            support_mask(5, fixed=[0]),
            E=E,
            G=G,
            A=RECT.A,
            Iy=RECT.Iy,
            Iz=RECT.Iz,
            J=RECT.J,
        )
        with pytest.raises(
            AnalysisError,
            match=r"part of the frame with node 1 \(2 nodes\) "
            r"has no support",
        ):
            analyse(model, point_load(5, 4, (0, 0, -1e3)))

    @pytest.mark.slow
    @settings(max_examples=60, deadline=None)
    @given(chain_frames())
    def test_every_unsupported_part_is_found_and_named(self, model):
        graph = nx.Graph()
        graph.add_nodes_from(range(model.n_nodes))
        graph.add_edges_from(model.elements.tolist())
        held = model.supports.any(axis=1)
        floating = set()
        for part in nx.connected_components(graph):
            if not held[list(part)].any():
                floating |= part
        loads = np.zeros((model.n_nodes, 6))
        loads[:, 2] = -1e3
        if floating:
            with pytest.raises(AnalysisError, match="has no support") as caught:
                analyse(model, loads)
            named = int(caught.value.reason.split("the part of the frame with node ")[1].split()[0])
            assert named in floating
            return
        # a tree of rigid-jointed bars fixed somewhere in each part is stable
        result = analyse(model, loads)
        free = ~model.supports.reshape(-1)
        k = assemble(model).stiffness
        np.testing.assert_allclose(
            result.displacements.reshape(-1)[free],
            spsolve(k, loads.reshape(-1)[free]),
            rtol=1e-7,
            atol=1e-12,
        )


class TestValidation:
    @staticmethod
    def build(**overrides):
        args = dict(
            nodes=[[0, 0, 0], [1, 0, 0], [1, 1, 0]],
            elements=[[0, 1], [1, 2]],
            supports=support_mask(3, fixed=[0]),
            E=E,
            G=G,
            A=RECT.A,
            Iy=RECT.Iy,
            Iz=RECT.Iz,
            J=RECT.J,
        )
        args.update(overrides)
        return FrameModel(**args)

    @pytest.mark.parametrize(
        ("overrides", "message"),
        [
            ({"elements": [[0, 1], [1, 1]]}, "element 1 .*zero length"),
            (
                {"nodes": [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "elements": [[0, 1], [0, 2]]},
                "element 1 .*zero length",
            ),
            ({"elements": [[0, 1], [1, 3]]}, "element 1 references"),
            ({"elements": [[0, 1], [-1, 2]]}, "element 1 references"),
            ({"elements": [[0.0, 1.0], [1.0, 2.0]]}, "integer"),
            ({"nodes": [[0, 0, 0], [1, np.nan, 0], [1, 1, 0]]}, "node 1 .*non-finite"),
            ({"nodes": [[0, 0], [1, 0], [1, 1]]}, r"shape \(n, 3\)"),
            ({"A": [RECT.A, -1.0]}, "element 1: A"),
            ({"J": [RECT.J, np.inf]}, "element 1: J"),
            ({"Iy": [1.0, 2.0, 3.0]}, "Iy must be"),
            ({"supports": np.zeros((3, 5), dtype=bool)}, "supports"),
            ({"supports": np.zeros((3, 6))}, "supports"),
        ],
    )
    def test_invalid_input_names_the_culprit(self, overrides, message):
        with pytest.raises(FrameModelError, match=message):
            self.build(**overrides)

    def test_invalid_loads(self):
        model = self.build()
        with pytest.raises(FrameModelError, match="loads must have shape"):
            analyse(model, np.zeros((1, 2, 6)))
        bad = np.zeros((2, 3, 6))
        bad[1, 2, 4] = np.nan
        with pytest.raises(FrameModelError, match="load case 1: .*node 2 ry"):
            analyse(model, bad)

    def test_model_is_immutable_and_copies_its_inputs(self):
        nodes = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], dtype=float)
        model = self.build(nodes=nodes)
        nodes[1, 0] = 99.0
        assert model.nodes[1, 0] == 1.0
        with pytest.raises(ValueError, match="read-only"):
            model.nodes[0, 0] = 1.0
        with pytest.raises(dataclasses.FrozenInstanceError):
            model.E = 1.0  # type: ignore[misc]
        result = analyse(model, point_load(3, 2, (0, 0, -1.0)))
        with pytest.raises(ValueError, match="read-only"):
            result.displacements[0, 0, 0] = 1.0

    def test_from_sections(self):
        model = FrameModel.from_sections(
            [[0, 0, 0], [1, 0, 0], [2, 0, 0]],
            [[0, 1], [1, 2]],
            support_mask(3, fixed=[0]),
            [CHS_114_3X4, CHS_457_2X6_3],
            np.array([1, 0]),
        )
        np.testing.assert_array_equal(model.A, [CHS_457_2X6_3.A, CHS_114_3X4.A])
        np.testing.assert_array_equal(model.E, [E, E])
        with pytest.raises(FrameModelError, match="element 1 uses section 2"):
            FrameModel.from_sections(
                [[0, 0, 0], [1, 0, 0], [2, 0, 0]],
                [[0, 1], [1, 2]],
                support_mask(3),
                [CHS_114_3X4],
                np.array([0, 2]),
            )


def test_load_helpers():
    loads = surface_load(np.array([1.0, 0.5]), 2e3)
    np.testing.assert_array_equal(loads, [[0, 0, -2e3, 0, 0, 0], [0, 0, -1e3, 0, 0, 0]])
    sideways = surface_load(np.array([2.0]), 1e3, direction=(3.0, 4.0, 0.0))
    np.testing.assert_allclose(sideways[0, :3], [1.2e3, 1.6e3, 0.0])
    mask = support_mask(3, pinned=[0], fixed=[2])
    np.testing.assert_array_equal(mask.sum(axis=1), [3, 0, 6])
