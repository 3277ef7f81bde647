"""Plan drawings of a coarse mesh with its strips coloured by group (for the supermesh
studies): the coarse edges in grey (boundary in red), each strip as the polyline through the
midpoints of its rungs and the centroids of its faces, singularities in pink."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from grammar_evo.mesh.quadmesh import QuadMesh  # noqa: E402

GROUP_COLOURS = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#9467bd",
    "#8c564b",
    "#17becf",
    "#bcbd22",
    "#7f7f7f",
    "#e377c2",
    "#d62728",
)


def strip_polyline(mesh: QuadMesh, s: int) -> np.ndarray:
    """Plan polyline of strip ``s``: rung midpoints alternating with face centroids."""
    xy = mesh.vertices[:, :2]
    strip = mesh.strips[s]
    points = []
    rungs = list(strip.rungs)
    if strip.closed:
        rungs.append(rungs[0])
    for i, face in enumerate(strip.faces):
        a, b = rungs[i]
        points.append((xy[a] + xy[b]) / 2)
        points.append(xy[list(mesh.cycles[face])].mean(axis=0))
    a, b = rungs[len(strip.faces)]
    points.append((xy[a] + xy[b]) / 2)
    return np.array(points)


def draw_strips(
    ax, mesh: QuadMesh, groups: Sequence[Sequence[int]], title: str = "", labels: bool = True
) -> None:
    """Draw ``mesh`` in plan on ``ax`` with its strips coloured by group."""
    xy = mesh.vertices[:, :2]
    inner = [xy[[u, v]] for u, v in mesh.edges if (u, v) not in mesh.boundary_edges]
    outer = [xy[[u, v]] for u, v in mesh.boundary_edges]
    ax.add_collection(LineCollection(inner, colors="#9a9a9a", linewidths=0.8))
    ax.add_collection(LineCollection(outer, colors="#d62728", linewidths=1.4))
    for g, members in enumerate(groups):
        colour = GROUP_COLOURS[g % len(GROUP_COLOURS)]
        for k, s in enumerate(members):
            line = strip_polyline(mesh, s)
            # a small offset per strip keeps overlapping strips apart
            jitter = 0.06 * (k - (len(members) - 1) / 2)
            ax.plot(
                line[:, 0] + jitter,
                line[:, 1] + jitter,
                color=colour,
                lw=2.2,
                alpha=0.85,
                label=f"group {g}" if k == 0 else None,
            )
            if labels:
                mid = line[len(line) // 2]
                ax.text(
                    mid[0],
                    mid[1],
                    str(s),
                    fontsize=6,
                    color=colour,
                    ha="center",
                    va="center",
                    bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none"},
                )
    sing = list(mesh.singularities)
    if sing:
        ax.scatter(
            xy[sing, 0], xy[sing, 1], s=22, c="#e377c2", zorder=4, edgecolors="k", linewidths=0.4
        )
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.axis("off")
    if title:
        ax.set_title(title, fontsize=8)


def save_strip_figure(
    mesh: QuadMesh, groups: Sequence[Sequence[int]], path: str | Path, title: str = ""
) -> Path:
    """Draw one mesh with its strip groups and a legend; write a PNG at ``path``."""
    fig, ax = plt.subplots(figsize=(6.0, 4.6))
    draw_strips(ax, mesh, groups, title)
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7, frameon=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def draw_meshes(meshes: Sequence[tuple[str, QuadMesh]], path: str | Path, columns: int = 8) -> Path:
    """A sheet of small plan drawings (coarse edges, boundary red, singularities pink)."""
    n = len(meshes)
    rows = max(1, -(-n // columns))
    fig, axes = plt.subplots(rows, columns, figsize=(columns * 1.8, rows * 1.5), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, (title, mesh) in zip(axes.flat, meshes, strict=False):
        xy = mesh.vertices[:, :2]
        inner = [xy[[u, v]] for u, v in mesh.edges if (u, v) not in mesh.boundary_edges]
        outer = [xy[[u, v]] for u, v in mesh.boundary_edges]
        ax.add_collection(LineCollection(inner, colors="k", linewidths=0.6))
        ax.add_collection(LineCollection(outer, colors="#d62728", linewidths=1.0))
        sing = list(mesh.singularities)
        if sing:
            ax.scatter(xy[sing, 0], xy[sing, 1], s=8, c="#e377c2", zorder=3)
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_title(title, fontsize=6)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
