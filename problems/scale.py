"""A scalable family of pillow problems with g = 8 … 32 strip groups (beyond enumeration).

Every member starts from the pillow's union supermesh (17 strips, computed by the similarity
algebra from designs A and B) and grows by heuristic strip additions, read as waypoint rules:

* a *ring*: a closed strip along the whole boundary (more strips following the edge);
* a *spoke*: a strip from a boundary vertex to the centre pole, ending there in a new
  pseudo-quad (one more load path from the point load).

Its genes are the strip groups under a symmetry that shrinks as g grows: both mirrors for
g = 8, the mirror about the x axis for g = 12 and 16 (spokes added in mirror pairs), none for
g ≥ 20 (every strip is a gene). The evaluator is the pillow's.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from grammar_evo.design.groups import mirror, strip_groups
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import DesignSpace
from grammar_evo.evaluators import PillowEvaluator, pillow_config
from grammar_evo.grammar.rules import AddStrip, AddStrips, Rule, apply_rules
from grammar_evo.mesh.embedding import parametric_square
from grammar_evo.mesh.quadmesh import QuadMesh
from problems.catalog import pillow_mesh
from problems.pillow import CORNERS, SIDE, square_anchors

RING = AddStrip(CORNERS, along_boundary=True, closed=True, label="ring")


def spoke(x: float, y: float) -> AddStrip:
    """A strip from the boundary vertex nearest ``(x, y)`` to the centre pole."""
    return AddStrip(((x, y), (0.0, 0.0)), label=f"spoke from ({x:g}, {y:g})")


# spokes in mirror pairs about the x axis (y -> -y), each pair read on the same mesh
SPOKE_PAIRS = tuple(
    AddStrips((spoke(x, -y), spoke(x, y)), label=f"spokes from ({x:g}, ±{y:g})")
    for x, y in ((-2.5, 5.0), (2.5, 5.0), (-5.0, 2.5), (5.0, 2.5))
)
SPOKES = tuple(s for pair in SPOKE_PAIRS for s in pair.additions)


@dataclass(frozen=True)
class ScaleMember:
    """How member g is built: the extra rules and the symmetry of its groups."""

    g: int
    rules: tuple[Rule, ...]
    mirrors: tuple[str, ...]


MEMBERS = {
    8: ScaleMember(8, (RING,), ("x", "y")),
    12: ScaleMember(12, (RING,), ("x",)),
    16: ScaleMember(16, (RING, *SPOKE_PAIRS), ("x",)),
    20: ScaleMember(20, (RING, SPOKES[0], SPOKES[2]), ()),
    24: ScaleMember(24, (RING, *SPOKES[:4], RING, SPOKES[4]), ()),
    32: ScaleMember(32, (RING, *SPOKES[:4], RING, *SPOKES[4:], RING, RING, RING, RING, RING), ()),
}


@cache
def scale_space(g: int) -> DesignSpace:
    """The design space of member ``g``.

    Raises
    ------
    KeyError
        If ``g`` is not a member of the family.
    """
    member = MEMBERS[g]
    mesh, _ = apply_rules(pillow_mesh(), member.rules, parametric_square(SIDE), square_anchors)
    groups = strip_groups(mesh, [mirror(a) for a in member.mirrors], tolerance=0.05)
    space = DesignSpace(mesh, groups)
    if space.n_genes != g:
        raise RuntimeError(f"scale member {g} has {space.n_genes} groups")
    return space


def scale_mesh(g: int) -> QuadMesh:
    return scale_space(g).supermesh


def build_scale(g: int = 8, target_faces: int = 500) -> DesignProblem:
    """The member of the family with ``g`` strip groups (8, 12, 16, 20, 24 or 32)."""
    if g not in MEMBERS:
        from grammar_evo.errors import ConfigError

        raise ConfigError(f"problem 'scale': g must be one of {sorted(MEMBERS)}, got {g}")
    config = pillow_config(
        span=SIDE, height=2.0, centre=(0.0, 0.0), target_faces=target_faces, reject_concave=False
    )
    return DesignProblem(
        f"scale{g}",
        scale_space(g),
        PillowEvaluator(config),
        ("L", "E_M", "E_P"),
        {"g": g, "mirrors": MEMBERS[g].mirrors},
    )
