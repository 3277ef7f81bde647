"""Strip groups under mirror symmetries and genome decoding, derived by hand on grids."""

import numpy as np
import pytest

from grammar_evo.design.groups import mirror, strip_groups
from grammar_evo.design.space import DesignSpace, as_genome, decode, genome_index
from grammar_evo.errors import ConfigError
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.mesh.primitives import grid, pole_disc


def centred_grid(n, m):
    g = grid(n, m, size=(n, m))
    return g.with_vertices(g.vertices - [n / 2, m / 2, 0])


def columns_and_rows(mesh):
    """Strip indices of the columns (by x) and rows (by y) of a grid: a column's face centres
    share one x."""

    def centres(s):
        return np.array(
            [mesh.vertices[list(mesh.faces[f])].mean(axis=0) for f in mesh.strips[s].faces]
        )

    cols = [s for s in range(mesh.n_strips) if np.ptp(centres(s)[:, 0]) < 1e-9]
    rows = [s for s in range(mesh.n_strips) if s not in cols]
    cols.sort(key=lambda s: centres(s)[0, 0])
    rows.sort(key=lambda s: centres(s)[0, 1])
    return cols, rows


def test_mirror_matrices():
    assert np.allclose(mirror("x") @ [1, 2, 3], [1, -2, 3])
    assert np.allclose(mirror("y") @ [1, 2, 3], [-1, 2, 3])
    assert np.allclose(mirror((1, 1)) @ [1, 0, 0], [0, 1, 0])
    with pytest.raises(ConfigError, match="mirror axis"):
        mirror("z")


def test_twofold_symmetry_groups_of_a_3x4_grid():
    g = centred_grid(3, 4)
    cols, rows = columns_and_rows(g)
    groups = strip_groups(g, [mirror("x"), mirror("y")])
    expected = {
        frozenset([cols[0], cols[2]]),
        frozenset([cols[1]]),
        frozenset([rows[0], rows[3]]),
        frozenset([rows[1], rows[2]]),
    }
    assert {frozenset(x) for x in groups} == expected


def test_diagonal_mirror_joins_rows_and_columns():
    g = centred_grid(3, 3)
    groups = strip_groups(g, [mirror("x"), mirror("y"), mirror((1, 1))])
    assert sorted(len(x) for x in groups) == [2, 4]


def test_roughly_symmetric_positions_still_find_the_symmetry():
    g = centred_grid(3, 3)
    rng = np.random.default_rng(0)
    noisy = g.with_vertices(g.vertices + rng.normal(scale=0.05, size=g.vertices.shape) * [1, 1, 0])
    assert strip_groups(noisy, [mirror("x")]) == strip_groups(g, [mirror("x")])


def test_group_override_is_checked():
    g = grid(2, 2)
    assert strip_groups(g, override=[[0, 1], [2, 3]]) == ((0, 1), (2, 3))
    with pytest.raises(ConfigError, match="exactly once"):
        strip_groups(g, override=[[0, 1], [1, 2, 3]])
    with pytest.raises(ConfigError, match="partition"):
        DesignSpace(g, ((0, 1),))


def test_decoding_every_genome_of_a_grid():
    g = centred_grid(3, 3)
    groups = strip_groups(g, [mirror("x"), mirror("y")])
    space = DesignSpace(g, groups)
    assert space.n_genes == 4
    cols, rows = columns_and_rows(g)
    col_groups = [i for i, grp in enumerate(groups) if set(grp) <= set(cols)]
    valid = 0
    for k in range(16):
        genome = as_genome(k, 4)
        design = decode(space, genome)
        keeps_column = any(genome[i] for i in col_groups)
        keeps_row = any(genome[i] for i in range(4) if i not in col_groups)
        # a design needs at least one column and one row; every grid reduces to one quad
        assert design.valid == (keeps_column and keeps_row), design.reason
        if design.valid:
            valid += 1
            assert design.key == canonical_key(grid(1, 1))
        else:
            assert design.mesh is None and design.reason
        assert genome_index(genome) == k
    assert valid == 9


def test_decoding_that_deletes_every_face_is_invalid_with_the_reason():
    disc = pole_disc(3)
    ring = next(i for i, s in enumerate(disc.strips) if s.closed)
    others = tuple(i for i in range(disc.n_strips) if i != ring)
    space = DesignSpace(disc, ((ring,), others))
    # each of the three pseudo-quads lies on the ring and on one radial strip: deleting the
    # ring, or the radial strips, deletes every face
    for genome in [(True, False), (False, True), (False, False)]:
        design = decode(space, genome)
        assert not design.valid and design.mesh is None
        assert design.reason == "invalid mesh: empty mesh: every face was deleted"
    whole = decode(space, (True, True))
    assert whole.valid and whole.key == canonical_key(disc)


def test_genome_errors():
    with pytest.raises(ValueError, match="does not fit"):
        as_genome(16, 4)
    with pytest.raises(ValueError, match="3 genes"):
        as_genome([1, 0, 1], 4)
