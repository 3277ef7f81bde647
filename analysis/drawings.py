"""Pictures of one design (matplotlib, Agg), three panels side by side:

1. its coarse topology in plan: edges black, the boundary red, singular vertices marked by
   kind (interior valence other than 4, boundary valence other than 3, poles), and each strip
   drawn through its rungs' midpoints in the colour of its strip group (the gene that keeps
   it; :func:`analysis.designs.strip_genes`), or of its own when that is not known;
2. its dense geometry as a shaded axonometric view (faces lit by one light from above);
3. its dense geometry in plan coloured by height (or by any value per vertex).

A design whose evaluator keeps no dense geometry is drawn with its coarse mesh in panels 2
and 3, as the panel titles say.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from analysis.designs import RebuiltDesign  # noqa: E402

BLACK, RED = "#000000", "#d62728"
# singular vertex kinds: marker, colour, legend text
SINGULAR = {
    "interior": ("o", "#e377c2", "interior valence ≠ 4"),
    "boundary": ("s", "#ff7f0e", "boundary valence ≠ 3"),
    "pole": ("*", "#9467bd", "pole"),
}
LIGHT = np.array([-0.4, -0.5, 1.0]) / np.linalg.norm([-0.4, -0.5, 1.0])
SURFACE = np.array([0.55, 0.7, 0.85])
# strip colours: tab20 without its reds, which are the boundary's
PALETTE = tuple(plt.get_cmap("tab20")(k) for k in range(20) if k not in (6, 7))


def singular_kinds(mesh) -> dict[str, list[int]]:
    """The singular vertices of a coarse mesh by kind: ``pole``, ``boundary`` (valence ≠ 3)
    and ``interior`` (valence ≠ 4); a pole counts as a pole only."""
    kinds: dict[str, list[int]] = {k: [] for k in SINGULAR}
    for v in mesh.singularities:
        kind = (
            "pole" if v in mesh.poles else "boundary" if v in mesh.boundary_vertices else "interior"
        )
        kinds[kind].append(v)
    return kinds


def _coarse_plan(item: RebuiltDesign) -> tuple[np.ndarray, dict[tuple[int, int], np.ndarray]]:
    """Coarse vertex positions and edge polylines: along the dense mesh when there is one."""
    mesh, dense = item.mesh, item.dense
    if dense is not None and len(getattr(dense, "coarse_edge_paths", ())) == len(mesh.edges):
        xyz = np.asarray(dense.vertices, dtype=float)
        paths = {
            tuple(e): xyz[p]
            for e, p in zip(dense.coarse_edges.tolist(), dense.coarse_edge_paths, strict=True)
        }
        return xyz[dense.coarse_vertices], paths
    xyz = np.asarray(mesh.vertices, dtype=float)
    return xyz, {(u, v): xyz[[u, v]] for u, v in mesh.edges}


def _strip_line(strip, points, paths) -> np.ndarray:
    """A strip as the polyline through the midpoints of its rungs (a pole end at the pole)."""
    mids = []
    for u, v in strip.rungs:
        if u == v:
            mids.append(points[u, :2])
            continue
        path = paths[(u, v)] if u < v else paths[(v, u)][::-1]
        mids.append(
            path[len(path) // 2, :2]
            if len(path) % 2
            else path[[len(path) // 2 - 1, len(path) // 2], :2].mean(axis=0)
        )
    if strip.closed:
        mids.append(mids[0])
    return np.array(mids)


def strip_colours(item: RebuiltDesign) -> tuple[list, str]:
    """Each strip's colour and what the colours stand for."""
    n = len(PALETTE)
    if item.strip_genes is None:
        return [PALETTE[s % n] for s in range(item.mesh.n_strips)], "strip (own)"
    return [PALETTE[genes[0] % n] if genes else "#999999" for genes in item.strip_genes], "gene"


def draw_topology(ax, item: RebuiltDesign) -> None:
    """Draw the coarse topology of a design in plan on ``ax`` (with a legend of strips)."""
    mesh = item.mesh
    points, paths = _coarse_plan(item)
    boundary = mesh.boundary_edges
    ax.add_collection(
        LineCollection(
            [p[:, :2] for e, p in paths.items() if e not in boundary],
            colors=BLACK,
            linewidths=0.8,
            zorder=2,
        )
    )
    ax.add_collection(
        LineCollection(
            [p[:, :2] for e, p in paths.items() if e in boundary],
            colors=RED,
            linewidths=1.6,
            zorder=2,
        )
    )
    colours, meaning = strip_colours(item)
    handles, seen = [], set()
    for s, strip in enumerate(mesh.strips):
        ax.plot(
            *_strip_line(strip, points, paths).T,
            color=colours[s],
            lw=2.6,
            alpha=0.75,
            zorder=1,
            solid_capstyle="round",
        )
        label = (
            f"strip {s}"
            if item.strip_genes is None
            else "gene " + "+".join(map(str, item.strip_genes[s]))
        )
        if label not in seen:
            seen.add(label)
            handles.append(Line2D([], [], color=colours[s], lw=2.6, label=label))
    for kind, vertices in singular_kinds(mesh).items():
        if vertices:
            marker, colour, text = SINGULAR[kind]
            ax.scatter(
                points[vertices, 0],
                points[vertices, 1],
                s=46,
                marker=marker,
                c=colour,
                edgecolors=BLACK,
                linewidths=0.5,
                zorder=4,
            )
            handles.append(
                Line2D(
                    [],
                    [],
                    ls="",
                    marker=marker,
                    color=colour,
                    mec=BLACK,
                    label=f"{text} ({len(vertices)})",
                )
            )
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.axis("off")
    ax.set_title(
        f"coarse topology: {mesh.n_faces} faces, {mesh.n_strips} strips\n(colour: {meaning})",
        fontsize=8,
    )
    ax.legend(
        handles=handles,
        fontsize=6,
        loc="upper left",
        bbox_to_anchor=(0.0, -0.02),
        ncol=3,
        frameon=False,
        handlelength=1.2,
        columnspacing=0.8,
    )


def _surface(item: RebuiltDesign) -> tuple[np.ndarray, list[np.ndarray], bool]:
    """Vertex positions and face polygons of the dense mesh, else of the coarse one."""
    if item.dense is not None:
        xyz = np.asarray(item.dense.vertices, dtype=float)
        faces = [list(dict.fromkeys(f)) for f in np.asarray(item.dense.faces).tolist()]
        return xyz, faces, True
    xyz = np.asarray(item.mesh.vertices, dtype=float)
    return xyz, [list(dict.fromkeys(f)) for f in item.mesh.faces], False


def face_shades(xyz: np.ndarray, faces: Sequence[Sequence[int]]) -> np.ndarray:
    """The light each face receives (0.25 in shadow to 1 facing :data:`LIGHT`), from its
    normal (Newell's method, so that non-planar quads get their mean normal)."""
    out = np.empty(len(faces))
    for k, f in enumerate(faces):
        p = xyz[f]
        q = np.roll(p, -1, axis=0)
        n = np.array(
            [
                np.sum((p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2])),
                np.sum((p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0])),
                np.sum((p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1])),
            ]
        )
        norm = np.linalg.norm(n)
        out[k] = 0.25 + 0.75 * (abs(n @ LIGHT) / norm if norm > 0 else 0.0)
    return out


def draw_axonometric(ax, item: RebuiltDesign) -> None:
    """Draw the design's surface as a shaded axonometric view on a 3D ``ax``."""
    xyz, faces, dense = _surface(item)
    shades = face_shades(xyz, faces)
    colours = np.clip(SURFACE[None, :] * shades[:, None], 0, 1)
    ax.add_collection3d(
        Poly3DCollection(
            [xyz[f] for f in faces],
            facecolors=colours,
            edgecolors=(0.15, 0.15, 0.2, 0.5),
            linewidths=0.2,
        )
    )
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    span = hi - lo
    flat = max(span[2], 1e-3 * span[:2].max())
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], lo[2] + flat)
    ax.set_box_aspect((span[0], span[1], max(span[2], 0.02 * span[:2].max())))
    ax.view_init(elev=32, azim=-55)
    ax.set_axis_off()
    # a 3D axes' title floats far above its box: the caption goes below it instead
    ax.text2D(
        0.5,
        0.02,
        "axonometric view"
        + ("" if dense else " (coarse mesh)")
        + f": rise {span[2]:.3g} m over a {span[0]:.3g} × {span[1]:.3g} m plan",
        transform=ax.transAxes,
        ha="center",
        fontsize=8,
    )


def draw_height_plan(
    fig, ax, item: RebuiltDesign, values: np.ndarray | None = None, label: str = "height z [m]"
) -> None:
    """Draw the design's surface in plan on ``ax``, each face coloured by the mean of
    ``values`` over its vertices (default: the height z), with a colour bar."""
    xyz, faces, dense = _surface(item)
    values = xyz[:, 2] if values is None else np.asarray(values, dtype=float)
    face_values = np.array([values[f].mean() for f in faces])
    polys = PolyCollection(
        [xyz[f, :2] for f in faces],
        array=face_values,
        cmap="viridis",
        edgecolors=(0, 0, 0, 0.25),
        linewidths=0.2,
    )
    if np.ptp(face_values) == 0:  # a flat surface: one colour, the bar shows its value
        polys.set_clim(face_values[0] - 0.5, face_values[0] + 0.5)
    ax.add_collection(polys)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m]", fontsize=7)
    ax.set_ylabel("y [m]", fontsize=7)
    ax.tick_params(labelsize=6)
    bar = fig.colorbar(polys, ax=ax, fraction=0.046, pad=0.03)
    bar.set_label(label, fontsize=7)
    bar.ax.tick_params(labelsize=6)
    ax.set_title(
        "plan coloured by " + label.split(" [")[0] + ("" if dense else " (coarse mesh)"), fontsize=8
    )


def design_figure_png(
    item: RebuiltDesign, path: str | Path, title: str = "", dpi: int = 90
) -> Path:
    """Draw the three panels of one design and write them as a PNG beside ``path`` (no SVG:
    the shaded surface has thousands of polygons); return its path."""
    fig = plt.figure(figsize=(12.0, 4.6))
    # a fixed layout: a tight bounding box would draw the figure twice
    grid = fig.add_gridspec(
        1, 3, width_ratios=[1.0, 1.15, 1.1], wspace=0.12, left=0.02, right=0.96, bottom=0.2, top=0.8
    )
    draw_topology(fig.add_subplot(grid[0, 0]), item)
    draw_axonometric(fig.add_subplot(grid[0, 1], projection="3d"), item)
    draw_height_plan(fig, fig.add_subplot(grid[0, 2]), item)
    heading = title or f"design {item.design} (genome {item.genome})"
    fig.suptitle(heading + (f"\n{item.note}" if item.note else ""), fontsize=9)
    out = Path(path).with_suffix(".png")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
