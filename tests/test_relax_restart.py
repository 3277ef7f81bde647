"""A start the smoothing does not come back from is replaced by the Tutte embedding."""

from __future__ import annotations

import numpy as np
import pytest

from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import decode, parse_genome
from grammar_evo.geometry.curves import square
from grammar_evo.geometry.densify import densify
from grammar_evo.geometry.relax import RelaxConfig, relax, tutte_interior
from grammar_evo.mesh.primitives import grid


def test_tutte_interior_of_a_grid_is_the_regular_grid():
    # on a 4 x 4 grid of a 12 m square, the mean-of-neighbours positions with the boundary
    # held are the regular grid points (3 m apart), whatever the inner vertices held before
    mesh = densify(grid(4, 4, (12.0, 12.0)), 1)
    xy = mesh.vertices[:, :2].copy()
    free = np.setdiff1d(np.arange(mesh.n_vertices), mesh.boundary_vertices)
    expected = xy[free].copy()
    xy[free] = np.random.default_rng(0).uniform(0.0, 12.0, (len(free), 2))
    np.testing.assert_allclose(tutte_interior(mesh, free, xy), expected, atol=1e-12)


def folded_start():
    """A 3 x 3 grid of a 10 m square densified, and the same with its inner vertices thrown
    about the square (faces folded)."""
    dense = densify(grid(3, 3, (10.0, 10.0)), 4)
    xyz = dense.vertices.copy()
    inner = np.setdiff1d(np.arange(len(xyz)), dense.boundary_vertices)
    xyz[inner, :2] = np.random.default_rng(7).uniform(0.5, 9.5, (len(inner), 2))
    return dense, dense.with_vertices(xyz)


def test_a_folded_start_reaches_the_fixed_point_of_a_good_one():
    # the smoothing recovers from this start by itself; the fixed point is the design's
    good, folded = folded_start()
    config = RelaxConfig(tolerance=1e-10)
    expected = relax(good, square(10.0), config)
    result = relax(folded, square(10.0), config)
    assert expected.converged and result.converged
    assert np.abs(result.mesh.vertices - expected.mesh.vertices).max() < 1e-7


@pytest.mark.slow
def test_a_design_evaluates_alike_from_a_genome_whose_start_fails():
    # two genomes of one design of the gridshell family's g = 20: from the first one's decoded
    # placement the smoothing equations turn singular (faces collapse on the way), from the
    # second one's it converges; the design is one structure, so both give its metrics
    problem = get_problem("scale_gridshell", g=20)
    first, second = (decode(problem.space, parse_genome(s)) for s in GENOMES)
    assert first.key == second.key
    a, b = (problem.evaluator.evaluate(d.mesh) for d in (first, second))
    assert a.valid and b.valid
    for name in ("LP", "C", "D", "S"):
        assert a.metrics[name] == pytest.approx(b.metrics[name], rel=1e-6), name


GENOMES = ("00111011010100000000", "00111000000010000111")
