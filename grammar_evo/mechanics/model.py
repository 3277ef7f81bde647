"""Immutable frame model, support masks and nodal load helpers (SI units: m, N, N·m, Pa)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from grammar_evo.errors import FrameModelError
from grammar_evo.mechanics.sections import STEEL_S235, Material, Section

DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")
_PROPERTIES = ("E", "G", "A", "Iy", "Iz", "J")


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class FrameModel:
    """An immutable rigid-jointed space frame.

    Attributes
    ----------
    nodes : ndarray, shape (n, 3)
        Node coordinates in m.
    elements : ndarray of int, shape (m, 2)
        Start and end node of each bar; the start-to-end direction is the local x axis.
    supports : ndarray of bool, shape (n, 6)
        True where a DOF ``(ux, uy, uz, rx, ry, rz)`` is fixed.
    E, G : ndarray, shape (m,)
        Young's and shear moduli in Pa (scalars are broadcast).
    A, Iy, Iz, J : ndarray, shape (m,)
        Area (m²), second moments about local y and z, torsion constant (m⁴).
    Asy, Asz : ndarray, shape (m,), or None
        Shear areas (m²) for shear along local y and z: given, the bars are Timoshenko beams
        (shear deformation); None (the default), Euler–Bernoulli beams.
    """

    nodes: np.ndarray
    elements: np.ndarray
    supports: np.ndarray
    E: np.ndarray
    G: np.ndarray
    A: np.ndarray
    Iy: np.ndarray
    Iz: np.ndarray
    J: np.ndarray
    Asy: np.ndarray | None = None
    Asz: np.ndarray | None = None

    def __post_init__(self) -> None:
        nodes = np.array(self.nodes, dtype=float)
        if nodes.ndim != 2 or nodes.shape[1] != 3:
            raise FrameModelError(f"nodes must have shape (n, 3), got {nodes.shape}")
        bad = np.flatnonzero(~np.isfinite(nodes).all(axis=1))
        if bad.size:
            raise FrameModelError(f"node {bad[0]} has non-finite coordinates {nodes[bad[0]]}")
        n = nodes.shape[0]

        elements = np.array(self.elements)
        if elements.size == 0:
            elements = elements.reshape(0, 2).astype(np.int64)
        if elements.ndim != 2 or elements.shape[1] != 2:
            raise FrameModelError(f"elements must have shape (m, 2), got {elements.shape}")
        if not np.issubdtype(elements.dtype, np.integer):
            raise FrameModelError(f"elements must hold integer node indices, got {elements.dtype}")
        elements = elements.astype(np.int64)
        bad = np.flatnonzero(((elements < 0) | (elements >= n)).any(axis=1))
        if bad.size:
            raise FrameModelError(
                f"element {bad[0]} references node(s) {elements[bad[0]]} outside 0..{n - 1}"
            )
        lengths = np.linalg.norm(nodes[elements[:, 1]] - nodes[elements[:, 0]], axis=1)
        extent = max(1.0, float(np.ptp(nodes, axis=0).max())) if n else 1.0
        bad = np.flatnonzero(lengths <= 1e-12 * extent)
        if bad.size:
            i, j = elements[bad[0]]
            raise FrameModelError(f"element {bad[0]} (nodes {i}-{j}) has zero length")
        m = elements.shape[0]

        if (self.Asy is None) != (self.Asz is None):
            raise FrameModelError("shear areas Asy and Asz must be given together (or neither)")
        shear = () if self.Asy is None else ("Asy", "Asz")
        for name in (*_PROPERTIES, *shear):
            raw = np.asarray(getattr(self, name), dtype=float)
            if raw.ndim > 1 or (raw.ndim == 1 and raw.shape[0] != m):
                raise FrameModelError(
                    f"{name} must be a scalar or have shape ({m},), got {raw.shape}"
                )
            values = np.array(np.broadcast_to(raw, (m,)))
            bad = np.flatnonzero(~(np.isfinite(values) & (values > 0)))
            if bad.size:
                raise FrameModelError(
                    f"element {bad[0]}: {name} must be finite and positive, got {values[bad[0]]}"
                )
            object.__setattr__(self, name, _readonly(values))

        supports = np.array(self.supports)
        if supports.shape != (n, 6) or supports.dtype != bool:
            raise FrameModelError(
                f"supports must be a bool array of shape ({n}, 6), "
                f"got {supports.dtype} {supports.shape}"
            )
        object.__setattr__(self, "nodes", _readonly(nodes))
        object.__setattr__(self, "elements", _readonly(elements))
        object.__setattr__(self, "supports", _readonly(supports))

    @classmethod
    def from_sections(
        cls,
        nodes: np.ndarray,
        elements: np.ndarray,
        supports: np.ndarray,
        sections: Sequence[Section],
        section_index: np.ndarray,
        material: Material = STEEL_S235,
        shear: bool = False,
    ) -> FrameModel:
        """Build a model whose element ``e`` has section ``sections[section_index[e]]``; with
        ``shear``, Timoshenko beams with the sections' shear areas.

        Raises
        ------
        FrameModelError
            If the section index is out of range, or ``shear`` is asked of a section without
            shear areas.
        """
        index = np.asarray(section_index)
        m = len(np.asarray(elements).reshape(-1, 2))
        if index.shape != (m,) or not np.issubdtype(index.dtype, np.integer):
            raise FrameModelError(
                f"section_index must be {m} integers, got {index.dtype} {index.shape}"
            )
        bad = np.flatnonzero((index < 0) | (index >= len(sections)))
        if bad.size:
            raise FrameModelError(
                f"element {bad[0]} uses section {index[bad[0]]}, but only "
                f"{len(sections)} sections are given"
            )
        table = np.array([[s.A, s.Iy, s.Iz, s.J] for s in sections]).reshape(-1, 4)[index]
        areas = {}
        if shear:
            lacking = [i for i, s in enumerate(sections) if s.Asy is None or s.Asz is None]
            if lacking:
                raise FrameModelError(
                    f"section {lacking[0]} has no shear areas (Asy, Asz) "
                    "for an analysis with shear deformation"
                )
            both = np.array([[s.Asy, s.Asz] for s in sections]).reshape(-1, 2)[index]
            areas = {"Asy": both[:, 0], "Asz": both[:, 1]}
        return cls(
            nodes=nodes,
            elements=elements,
            supports=supports,
            E=material.E,
            G=material.G,
            A=table[:, 0],
            Iy=table[:, 1],
            Iz=table[:, 2],
            J=table[:, 3],
            **areas,
        )

    @property
    def n_nodes(self) -> int:
        return self.nodes.shape[0]

    @property
    def n_elements(self) -> int:
        return self.elements.shape[0]


def support_mask(n_nodes: int, pinned: Sequence[int] = (), fixed: Sequence[int] = ()) -> np.ndarray:
    """Supports array (n, 6): ``pinned`` nodes fix translations, ``fixed`` nodes fix all DOFs."""
    mask = np.zeros((n_nodes, 6), dtype=bool)
    mask[np.asarray(pinned, dtype=int), :3] = True
    mask[np.asarray(fixed, dtype=int), :] = True
    return mask


def surface_load(
    node_areas: np.ndarray, pressure: float, direction: Sequence[float] = (0.0, 0.0, -1.0)
) -> np.ndarray:
    """Nodal forces (n, 6) of a uniform surface load lumped to tributary areas.

    Parameters
    ----------
    node_areas : ndarray, shape (n,)
        Tributary area of each node in m².
    pressure : float
        Load intensity in N/m² (2 kN/m² is ``2e3``).
    direction : sequence of 3 floats
        Direction of the force (normalised here); default is gravity, −Z.
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    loads = np.zeros((len(node_areas), 6))
    loads[:, :3] = pressure * np.asarray(node_areas, dtype=float)[:, None] * d
    return loads


def point_load(
    n_nodes: int, node: int, force: Sequence[float], moment: Sequence[float] = (0.0, 0.0, 0.0)
) -> np.ndarray:
    """Nodal load array (n, 6) with a single force (N) and moment (N·m) at ``node``."""
    loads = np.zeros((n_nodes, 6))
    loads[node, :3] = force
    loads[node, 3:] = moment
    return loads
