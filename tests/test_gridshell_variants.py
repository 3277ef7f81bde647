"""The gridshell constructions: each follows section 3.1's text (eight additions on one quad,
ten strips, one boundary, a disc), and the study's counts (analysis/baseline_results.md,
"Supermesh study") are pinned under both density rules."""

import pytest

from grammar_evo.design.density_options import with_density
from grammar_evo.design.registry import get_problem
from grammar_evo.errors import ConfigError
from grammar_evo.mesh.isomorphism import is_isomorphic
from grammar_evo.search.decoding import decode_all
from problems.catalog import gridshell_mesh, saved_mesh
from problems.gridshell import gridshell_supermesh
from problems.gridshell_variants import CONSTRUCTIONS, DEFAULT_CONSTRUCTION, construction_space

# construction -> (group sizes, invalid genomes, designs by isomorphism + density); the group
# sizes follow from the rules (a strip on an axis of symmetry is its own group, a pair of
# mirrored additions one group of two, a quadruple one of four)
COUNTS = {
    "boundary_bands": ([1, 1, 2, 2, 2, 2], 15, 7),
    "rings_diagonal_poles": ([1, 1, 1, 1, 2, 4], 34, 14),
    "rings_half_rows": ([1, 1, 1, 1, 2, 4], 34, 17),
    "rings_half_columns": ([1, 1, 1, 1, 2, 4], 34, 17),
    "end_rings": ([1, 1, 2, 2, 2, 2], 32, 9),
    "pole_arcs": ([1, 1, 2, 2, 2, 2], 24, 13),
    "side_rings": ([1, 1, 2, 2, 2, 2], 23, 21),
    "side_pole_arcs": ([1, 1, 2, 2, 2, 2], 21, 27),
    "band_pole_arcs": ([1, 1, 2, 2, 2, 2], 20, 27),
    "end_rings_rows": ([1, 1, 2, 2, 2, 2], 22, 24),
    "rows_side_rings": ([1, 1, 2, 2, 2, 2], 17, 30),
    "two_rings_half_columns": ([1, 1, 1, 1, 2, 4], 22, 26),
    "two_rings_long_half_columns": ([1, 1, 1, 1, 2, 4], 19, 26),
}


def test_every_construction_is_pinned():
    assert set(COUNTS) == set(CONSTRUCTIONS)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(COUNTS))
def test_construction_follows_the_text(name):
    rules = CONSTRUCTIONS[name]().rules
    # eight additions on the initial quad, in symmetric pairs or quadruples (or single rings)
    assert sum(len(getattr(r, "additions", (r,))) for r in rules) == 8
    space = construction_space(name)
    mesh = space.supermesh
    assert mesh.n_strips == 10
    assert mesh.n_boundaries == 1 and mesh.euler_characteristic == 1
    sizes, invalid, designs = COUNTS[name]
    assert sorted(len(g) for g in space.groups) == sizes
    found = decode_all(space)
    assert sum(found.invalid.values()) == invalid
    assert len(found.genomes) == designs
    # the study found no construction where the narrower density rule counts otherwise
    assert len(decode_all(with_density(space, "enumerated")).genomes) == designs


def test_saved_supermeshes_are_their_constructions():
    assert is_isomorphic(gridshell_mesh(rebuild=True), gridshell_mesh())
    assert is_isomorphic(
        construction_space(DEFAULT_CONSTRUCTION).supermesh, saved_mesh("gridshell_supermesh")
    )
    assert is_isomorphic(
        construction_space("boundary_bands").supermesh, saved_mesh("gridshell_boundary_bands")
    )
    assert is_isomorphic(gridshell_supermesh()[0], gridshell_mesh(construction="boundary_bands"))


def test_the_registered_gridshell_takes_a_construction_and_a_density_rule():
    default = get_problem("gridshell")
    assert default.info["construction"] == "two_rings_half_columns"
    assert is_isomorphic(
        default.space.supermesh, construction_space(DEFAULT_CONSTRUCTION).supermesh
    )
    side = get_problem("gridshell", construction="side_rings", density="enumerated")
    assert side.objectives == ("LP", "C", "D", "S")
    assert side.space.reduce is not None and default.space.reduce is None
    assert is_isomorphic(side.space.supermesh, construction_space("side_rings").supermesh)
    with pytest.raises(ConfigError, match="gridshell construction must be one of"):
        get_problem("gridshell", construction="dome")
    with pytest.raises(ConfigError, match="density must be one of"):
        get_problem("gridshell", density="coarse")


def test_every_other_construction_ships_as_a_config():
    from pathlib import Path

    from grammar_evo.config import load_config

    runs = Path(__file__).resolve().parents[1] / "runs"
    for name in set(CONSTRUCTIONS) - {DEFAULT_CONSTRUCTION}:
        problem = load_config(runs / f"gridshell_{name}.toml").problem
        assert (problem.name, problem.params["construction"]) == ("gridshell", name)
    # the default is the main job's problem as registered
    assert load_config(runs / "gridshell.toml").problem.params == {}


def test_the_main_job_cannot_exhaust_its_space():
    # the README's main job must leave the search a front to find: its budget of unique
    # evaluations is below the 26 designs of the default construction (pinned above)
    from pathlib import Path

    from grammar_evo.config import load_config

    job = load_config(Path(__file__).resolve().parents[1] / "runs" / "gridshell.toml")
    found = decode_all(get_problem(job.problem.name, **job.problem.params).space)
    # the paper's designs are isomorphism classes; the search tells designs apart by design
    # key, which the evaluator's anchors may split further, never merge
    assert found.n_topologies == COUNTS[DEFAULT_CONSTRUCTION][2] <= len(found.genomes)
    assert job.termination.unique_evaluations < found.n_topologies
