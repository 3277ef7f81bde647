"""Shear deformation (Timoshenko beams, #16.5) against closed-form beam theory.

PyNite's members are Euler–Bernoulli only (its ``Member3D`` stiffness has no shear term), so
the reference is the closed form: a cantilever's tip deflects ``PL³/3EI + PL/(κGA)``, a
fixed-fixed beam under a central load ``PL³/192EI + PL/(4κGA)`` (the shear force ``P/2`` over
each half). Timoshenko's element is exact for end loads, so any number of elements gives it.
"""

from __future__ import annotations

import numpy as np
import pytest

from grammar_evo.mechanics import (
    CHS_457_2X6_3,
    STEEL_S235,
    FrameModel,
    FrameModelError,
    Section,
    analyse,
    support_mask,
)
from grammar_evo.mechanics.sections import TUBE_SHEAR_COEFFICIENT, circular_hollow_section

E, G = STEEL_S235.E, STEEL_S235.G
# distinct bending stiffnesses and shear areas tell the two local planes apart
SECTION = Section(A=4e-3, Iy=8e-6, Iz=2e-6, J=5e-6, Asy=1.5e-3, Asz=2.5e-3)
P = 1e4


def bar(direction, length, n_el, supports, section=SECTION, shear=True):
    d = np.asarray(direction, dtype=float)
    d /= np.linalg.norm(d)
    nodes = np.array([0.3, -0.2, 1.0]) + np.outer(np.linspace(0.0, length, n_el + 1), d)
    elements = np.column_stack([np.arange(n_el), np.arange(1, n_el + 1)])
    return FrameModel.from_sections(
        nodes,
        elements,
        supports(n_el + 1),
        [section],
        np.zeros(n_el, dtype=np.int64),
        STEEL_S235,
        shear=shear,
    )


def local_axes(direction):
    x = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    z = np.array([0.0, 0.0, 1.0]) - x[2] * x
    z /= np.linalg.norm(z)
    return x, np.cross(z, x), z


@pytest.mark.parametrize("direction", [(1, 0, 0), (1.0, 2.0, 0.5)])
@pytest.mark.parametrize("n_el", [1, 3])
def test_cantilever_tip_deflects_by_bending_plus_shear(direction, n_el):
    length = 0.8  # stubby: shear is a third of the deflection
    model = bar(direction, length, n_el, lambda n: support_mask(n, fixed=[0]))
    _, y, z = local_axes(direction)
    loads = np.zeros((2, n_el + 1, 6))
    loads[0, -1, :3] = P * y  # bends about local z: Iz, shear area Asy
    loads[1, -1, :3] = P * z  # bends about local y: Iy, shear area Asz
    u = analyse(model, loads).displacements[:, -1, :3]
    expected_y = P * length**3 / (3 * E * SECTION.Iz) + P * length / (G * SECTION.Asy)
    expected_z = P * length**3 / (3 * E * SECTION.Iy) + P * length / (G * SECTION.Asz)
    assert u[0] @ y == pytest.approx(expected_y, rel=1e-9)
    assert u[1] @ z == pytest.approx(expected_z, rel=1e-9)


def test_fixed_fixed_beam_under_a_central_load():
    length, section = 2.0, CHS_457_2X6_3
    model = bar((1, 0, 0), length, 2, lambda n: support_mask(n, fixed=[0, n - 1]), section)
    loads = np.zeros((1, 3, 6))
    loads[0, 1, 2] = -P
    w = -analyse(model, loads).displacements[0, 1, 2]
    kappa_a = TUBE_SHEAR_COEFFICIENT * section.A
    assert w == pytest.approx(
        P * length**3 / (192 * E * section.Iy) + P * length / (4 * G * kappa_a), rel=1e-9
    )


def test_without_shear_the_beams_are_euler_bernoulli():
    model = bar((1, 0, 0), 0.8, 2, lambda n: support_mask(n, fixed=[0]), shear=False)
    assert model.Asy is None
    loads = np.zeros((1, 3, 6))
    loads[0, -1, 1] = P
    u = analyse(model, loads).displacements[0, -1, 1]
    assert u == pytest.approx(P * 0.8**3 / (3 * E * SECTION.Iz), rel=1e-9)


def test_tube_shear_areas_and_missing_ones_are_named():
    tube = circular_hollow_section(0.2, 0.005)
    assert tube.Asy == tube.Asz == pytest.approx(0.5 * tube.A)
    plain = Section(A=4e-3, Iy=8e-6, Iz=2e-6, J=5e-6)
    with pytest.raises(FrameModelError, match="section 1 has no shear areas"):
        FrameModel.from_sections(
            np.eye(3),
            [[0, 1], [1, 2]],
            support_mask(3, fixed=[0]),
            [tube, plain],
            np.array([0, 1]),
            STEEL_S235,
            shear=True,
        )
    with pytest.raises(FrameModelError, match="given together"):
        FrameModel(
            np.eye(3)[:2],
            [[0, 1]],
            support_mask(2, fixed=[0]),
            E=E,
            G=G,
            A=1e-3,
            Iy=1e-6,
            Iz=1e-6,
            J=2e-6,
            Asy=5e-4,
        )
    with pytest.raises(ValueError, match="Asy=-1"):
        Section(A=4e-3, Iy=8e-6, Iz=2e-6, J=5e-6, Asy=-1.0, Asz=1e-3)
