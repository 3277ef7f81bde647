"""The scalable family: each member has its number of genes and contains the pillow union."""

import pytest

from grammar_evo.design.registry import get_problem
from grammar_evo.errors import ConfigError
from grammar_evo.grammar.deletion import delete_strips
from grammar_evo.mesh.isomorphism import is_isomorphic
from problems.catalog import pillow_mesh
from problems.scale import MEMBERS, scale_space


@pytest.mark.slow
@pytest.mark.parametrize("g", sorted(MEMBERS))
def test_member_has_g_genes_and_contains_the_pillow_supermesh(g):
    space = scale_space(g)
    assert space.n_genes == g
    base = pillow_mesh()
    mesh = space.supermesh
    # one strip per addition rule (a mirror pair of spokes adds two)
    added = sum(len(getattr(r, "additions", (r,))) for r in MEMBERS[g].rules)
    assert mesh.n_strips == base.n_strips + added
    # additions append faces, so the pillow's strips keep their numbers: deleting the others
    # gives the pillow supermesh back
    back = delete_strips(mesh, range(base.n_strips, mesh.n_strips))
    assert back.keeps_topology and is_isomorphic(back.mesh, base)


def test_without_symmetry_every_strip_is_a_gene():
    for g in (20, 24, 32):
        assert all(len(group) == 1 for group in scale_space(g).groups)


def test_unknown_member():
    with pytest.raises(ConfigError, match="g must be one of"):
        get_problem("scale", g=10)
