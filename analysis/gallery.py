"""The design gallery, like the paper's Figs. 17, 18, 23 and 24.

Each design is drawn in plan: the dense mesh in grey, the coarse mesh in black with its
boundary in red and its singularities in pink, and under it a bar chart of its normalised
metrics; Pareto designs get a bold title marked (Pareto).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from grammar_evo.mesh import QuadMesh  # noqa: E402

GREY, BLACK, RED, PINK = "#b0b0b0", "#000000", "#d62728", "#e377c2"


@dataclass(frozen=True)
class GalleryItem:
    """One design to draw: its title, coarse mesh, optional dense mesh (vertices, faces as
    corner lists) and normalised metrics."""

    title: str
    coarse: QuadMesh
    metrics: dict[str, float]
    dense_vertices: np.ndarray | None = None
    dense_faces: Sequence[Sequence[int]] | None = None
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


def draw_design(ax, item: GalleryItem) -> None:
    """Draw one design in plan on ``ax``."""
    if item.dense_vertices is not None and item.dense_faces is not None:
        ax.add_collection(LineCollection(
            _segments(np.asarray(item.dense_vertices), _dense_edges(item.dense_faces)),
            colors=GREY, linewidths=0.4))
    m = item.coarse
    interior = [e for e in m.edges if e not in m.boundary_edges]
    ax.add_collection(LineCollection(_segments(m.vertices, interior), colors=BLACK,
                                     linewidths=1.0))
    ax.add_collection(LineCollection(_segments(m.vertices, m.boundary_edges), colors=RED,
                                     linewidths=1.4))
    sing = list(m.singularities)
    if sing:
        ax.scatter(m.vertices[sing, 0], m.vertices[sing, 1], s=14, c=PINK, zorder=3)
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


def design_gallery(items: Sequence[GalleryItem], metric_names: Sequence[str],
                   path: str | Path, columns: int = 7) -> list[Path]:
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
    path = Path(path)
    written = []
    for suffix in (".png", ".svg"):
        out = path.with_suffix(suffix)
        fig.savefig(out, dpi=110, bbox_inches="tight")
        written.append(out)
    plt.close(fig)
    return written
