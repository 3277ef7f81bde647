"""A roof with a courtyard: a 12 m × 8 m rectangle around a 4 m × 3 m opening, two designs
made with the strip grammar and combined by the similarity algebra (``runs/courtyard.toml``).

Both designs start from the ten quads around the opening (a 4 × 3 grid without its two
middle cells) and first get a closed strip along the outer boundary (the common strip, as the
pillow's ring; a ring along the opening would wrap its corners in single, reflex faces):

* design A, load paths gathered at mid-span: two strips from the middle of the long sides,
  each ending in a pole at the first interior vertex;
* design B, load paths along the opening: four strips from the short sides to the corners of
  the opening, along its long edges.

After every rule the mesh is redrawn: the outer boundary on the rectangle and the opening's on
its own rectangle (each with a coarse vertex on every corner), the interior by Tutte's embedding.
"""

from __future__ import annotations

from grammar_evo.geometry.curves import Polygon
from grammar_evo.grammar.addition import add_strip
from grammar_evo.grammar.rules import AddStrip, AddStrips, waypoint_polyedge
from grammar_evo.grammar.tracking import add_strips
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.spec.meshes import redraw_on_curves

OUTER = ((-6.0, -4.0), (6.0, -4.0), (6.0, 4.0), (-6.0, 4.0))
OPENING = ((-2.0, -1.5), (2.0, -1.5), (2.0, 1.5), (-2.0, 1.5))

COMMON = AddStrip(OUTER, along_boundary=True, closed=True, label="ring along the outside")


ACROSS = AddStrips(
    tuple(
        AddStrip(((0.0, 4.0 * sy), (0.0, 2.7 * sy)), label=f"from the long side at y = {4 * sy:g}")
        for sy in (1.0, -1.0)
    ),
    label="design A: strips from the middle of the long sides, each "
    "ending in a pole at the first interior vertex",
)
ALONG = AddStrips(
    tuple(
        AddStrip(
            ((6.0 * sx, 1.5 * sy), (2.0 * sx, 1.5 * sy)),
            label=f"along y = {1.5 * sy:g} from the side x = {6 * sx:g}",
        )
        for sx in (1.0, -1.0)
        for sy in (1.0, -1.0)
    ),
    label="design B: strips from the short "
    "sides to the corners of the opening, along its long edges",
)


def base_ring() -> QuadMesh:
    """The ten quads around the opening."""
    xs, ys = (-6.0, -2.0, 0.0, 2.0, 6.0), (-4.0, -1.5, 1.5, 4.0)
    vertices = [(x, y) for y in ys for x in xs]
    faces = [
        (5 * j + i, 5 * j + i + 1, 5 * j + i + 6, 5 * j + i + 5)
        for j in range(3)
        for i in range(4)
        if j != 1 or i not in (1, 2)
    ]
    return QuadMesh(vertices, faces)


def redraw(mesh: QuadMesh) -> QuadMesh:
    """``mesh`` with its outer boundary on the rectangle, its inner one on the opening, the
    interior by Tutte's embedding."""
    return redraw_on_curves(mesh, Polygon(OUTER), (Polygon(OPENING),))


def build(rules) -> QuadMesh:
    """The base ring with ``rules`` applied in order, redrawn after each."""
    mesh = redraw(base_ring())
    for rule in rules:
        if isinstance(rule, AddStrip):
            mesh = add_strip(mesh, waypoint_polyedge(mesh, rule)).mesh
        else:
            polyedges = [waypoint_polyedge(mesh, r) for r in rule.additions]
            result = add_strips(mesh, polyedges, longest_first=False)
            if result.skipped:
                raise ValueError(f"rule {rule.label!r}: additions skipped {result.skipped}")
            mesh = result.mesh
        mesh = redraw(mesh)
    return mesh


def courtyard_inputs() -> tuple[QuadMesh, QuadMesh]:
    """Designs A (poles at mid-span) and B (strips along the opening)."""
    return build((COMMON, ACROSS)), build((COMMON, ALONG))
