"""The design gallery, like the paper's Figs. 17, 18, 23 and 24.

Each design is drawn in plan: the dense mesh in grey, the coarse mesh in black with its
boundary in red and its singularities in pink, and under it a bar chart of its normalised
metrics; Pareto designs get a bold title marked (Pareto).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from analysis.figures import save_figure  # noqa: E402
from grammar_evo.mesh.quadmesh import QuadMesh  # noqa: E402

GREY, BLACK, RED, PINK = "#b0b0b0", "#000000", "#d62728", "#e377c2"


@dataclass(frozen=True)
class GalleryItem:
    """One design to draw: its title, coarse mesh, normalised metrics and, when evaluated, its
    dense mesh (a :class:`~grammar_evo.geometry.DenseMesh`), on which the coarse edges are
    then drawn along their dense paths."""

    title: str
    coarse: QuadMesh
    metrics: dict[str, float]
    dense: Any = None
    pareto: bool = False


def _segments(xyz: np.ndarray, edges) -> np.ndarray:
    e = np.asarray(list(edges), dtype=int).reshape(-1, 2)
    return np.stack([xyz[e[:, 0], :2], xyz[e[:, 1], :2]], axis=1)


def _dense_edges(faces) -> set[tuple[int, int]]:
    edges = set()
    for f in faces:
        corners = [v for i, v in enumerate(f) if i == 0 or v != f[i - 1]]
        if len(corners) > 1 and corners[0] == corners[-1]:
            corners.pop()
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            edges.add((min(a, b), max(a, b)))
    return edges


def _coarse_lines(item: GalleryItem) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
    """Interior and boundary coarse edges as plan polylines, and singularity positions: along
    the dense mesh when there is one, else straight between coarse vertices."""
    m = item.coarse
    dense = item.dense
    if dense is not None and len(dense.coarse_edge_paths) == len(m.edges):
        xy = dense.vertices[:, :2]
        paths = {
            tuple(e): xy[p]
            for e, p in zip(dense.coarse_edges.tolist(), dense.coarse_edge_paths, strict=True)
        }
        points = xy[dense.coarse_vertices]
    else:
        paths = {(u, v): m.vertices[[u, v], :2] for u, v in m.edges}
        points = m.vertices[:, :2]
    interior = [p for e, p in paths.items() if e not in m.boundary_edges]
    boundary = [p for e, p in paths.items() if e in m.boundary_edges]
    return interior, boundary, points[list(m.singularities)]


def draw_design(ax, item: GalleryItem) -> None:
    """Draw one design in plan on ``ax``."""
    if item.dense is not None:
        ax.add_collection(
            LineCollection(
                _segments(item.dense.vertices, _dense_edges(item.dense.faces.tolist())),
                colors=GREY,
                linewidths=0.4,
            )
        )
    interior, boundary, singular = _coarse_lines(item)
    ax.add_collection(LineCollection(interior, colors=BLACK, linewidths=1.0))
    ax.add_collection(LineCollection(boundary, colors=RED, linewidths=1.4))
    if len(singular):
        ax.scatter(singular[:, 0], singular[:, 1], s=14, c=PINK, zorder=3)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.axis("off")
    title = f"{item.title} (Pareto)" if item.pareto else item.title
    ax.set_title(title, fontsize=8, fontweight="bold" if item.pareto else "normal")


def draw_bars(ax, item: GalleryItem, names: Sequence[str]) -> None:
    """Bar chart of the normalised metrics of one design (0 to 1)."""
    values = [item.metrics.get(n, np.nan) for n in names]
    ax.bar(range(len(names)), values, color="#4c72b0")
    ax.set_ylim(0, 1.05)
    ax.set_xticks(range(len(names)), names, fontsize=6)
    ax.tick_params(axis="y", labelsize=5)


def design_gallery(
    items: Sequence[GalleryItem], metric_names: Sequence[str], path: str | Path, columns: int = 7
) -> list[Path]:
    """Draw every design with its bar chart; write PNG and SVG next to ``path``.

    Returns the files written.
    """
    n = len(items)
    rows = max(1, -(-n // columns))
    fig = plt.figure(figsize=(columns * 1.9, rows * 2.8))
    grid = fig.add_gridspec(rows * 2, columns, height_ratios=[3, 1] * rows, hspace=0.35)
    for k, item in enumerate(items):
        r, c = divmod(k, columns)
        draw_design(fig.add_subplot(grid[2 * r, c]), item)
        draw_bars(fig.add_subplot(grid[2 * r + 1, c]), item, metric_names)
    return save_figure(fig, path)
