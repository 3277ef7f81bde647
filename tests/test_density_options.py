"""The narrower density rule: a decoded mesh merges only into a coarser decoded mesh."""

import pytest

from grammar_evo.design.density_options import (
    decode_raw,
    density_descendants,
    enumerated_classes,
    merge_into_enumerated,
    with_density,
)
from grammar_evo.design.space import DesignSpace, decode
from grammar_evo.errors import ConfigError
from grammar_evo.mesh.isomorphism import canonical_key, is_isomorphic
from grammar_evo.mesh.primitives import grid
from grammar_evo.search.decoding import decode_all


def keyed(*meshes):
    return {canonical_key(m): m for m in meshes}


def singles(mesh):
    return DesignSpace(mesh, tuple((s,) for s in range(mesh.n_strips)))


def test_descendants_of_a_grid_are_the_smaller_grids():
    # a 2 x 2 grid loses one strip at a time: 2 x 1 (= 1 x 2) and then 1 x 1
    found = density_descendants(grid(2, 2))
    assert set(found) == {canonical_key(grid(2, 1)), canonical_key(grid(1, 1))}
    assert density_descendants(grid(1, 1)) == {}


def test_merges_only_into_a_coarser_mesh_that_is_enumerated():
    g22, g31, g21, g11 = grid(2, 2), grid(3, 1), grid(2, 1), grid(1, 1)
    # 2 x 2 and 3 x 1 both reduce to the 1 x 1 grid, but neither reaches the other: without
    # the 1 x 1 grid (or the 2 x 1 grid they share) they stay two designs
    rep = merge_into_enumerated(keyed(g22, g31))
    assert len(set(rep.values())) == 2
    # with the 2 x 1 grid, a descendant of both, the three are one design named by it
    rep = merge_into_enumerated(keyed(g22, g31, g21))
    assert set(rep.values()) == {canonical_key(g21)}
    rep = merge_into_enumerated(keyed(g22, g31, g11))
    assert set(rep.values()) == {canonical_key(g11)}


def test_decode_raw_is_decode_without_the_reduction():
    space = singles(grid(3, 2))
    for i in range(2**space.n_genes):
        raw, design = decode_raw(space, i), decode(space, i)
        assert (raw.mesh is None) == (design.mesh is None)
        assert raw.reason == design.reason
        if raw.mesh is not None:
            assert raw.mesh.n_strips == design.n_strips
            assert raw.key == canonical_key(raw.mesh)


def test_classes_of_a_grid_space():
    # every strip of a 3 x 2 grid its own gene: all valid genomes are grids, and the 1 x 1
    # grid is among them, so the narrow rule leaves one design, as the full rule does
    space = singles(grid(3, 2))
    raws = [decode_raw(space, i) for i in range(2**space.n_genes)]
    genomes, meshes = enumerated_classes(raws)
    assert len(genomes) == 1
    (rep,) = meshes.values()
    assert is_isomorphic(rep, grid(1, 1))
    # 3 column strips and 2 row strips: a genome is valid when it keeps one of each
    assert sum(len(g) for g in genomes.values()) == (2**3 - 1) * (2**2 - 1)


def test_a_dense_design_stays_when_its_coarser_version_is_not_decoded():
    # a 3 x 1 grid: one row strip through 3 faces, three one-face column strips
    mesh = grid(3, 1)
    row = tuple(s for s in range(mesh.n_strips) if len(mesh.strips[s].faces) == 3)
    cols = tuple(s for s in range(mesh.n_strips) if s not in row)
    # all columns one gene: the only valid genome keeps everything (clearing either gene
    # empties the mesh); the full rule reduces it to the 1 x 1 grid, the narrow one keeps it
    space = DesignSpace(mesh, (row, cols))
    (full,) = decode_all(space).genomes
    (narrow,) = decode_all(with_density(space, "enumerated")).genomes
    assert full == canonical_key(grid(1, 1))
    assert narrow == canonical_key(grid(3, 1))
    # with a gene for one column alone the 1 x 1 grid is decoded, and everything merges in it
    space = DesignSpace(mesh, (row, cols[:1], cols[1:]))
    found = decode_all(with_density(space, "enumerated")).genomes
    assert list(found) == [canonical_key(grid(1, 1))]
    # genomes 0b111 (3 x 1), 0b011 (1 x 1), 0b101 (2 x 1): bit 0 is the row's gene
    assert found[canonical_key(grid(1, 1))] == [3, 5, 7]


def test_the_option_refuses_unknown_rules_and_foreign_meshes():
    space = singles(grid(2, 1))
    with pytest.raises(ConfigError, match="density must be one of"):
        with_density(space, "coarse")
    narrow = with_density(space, "enumerated")
    with pytest.raises(ConfigError, match="not the decoding of a genome"):
        narrow.reduce(grid(4, 4))
    assert with_density(narrow, "full").reduce is None
