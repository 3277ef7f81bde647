"""Design pictures: strips followed to the genes that keep them, singular vertices by kind,
face shading from the light, the three-panel picture of a design, and the explorer's data."""

import json
from itertools import product

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from analysis.designs import rebuild_design, strip_genes  # noqa: E402
from analysis.drawings import (  # noqa: E402
    LIGHT,
    design_figure_png,
    draw_topology,
    face_shades,
    singular_kinds,  # noqa: E402
)
from analysis.interactive import explorer, explorer_data  # noqa: E402
from grammar_evo.design.registry import get_problem  # noqa: E402
from grammar_evo.design.space import DesignSpace, decode  # noqa: E402
from grammar_evo.mesh.primitives import grid, pole_disc  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


def test_a_space_without_density_strips_maps_each_strip_to_its_own_gene():
    # the pole disc has no density-only strip: its design is the supermesh itself
    groups = ((0, 1), (2,), (3, 4))
    space = DesignSpace(pole_disc(4), groups)
    genome = (True, True, True)
    genes = strip_genes(space, genome, decode(space, genome).mesh)
    assert genes == ((0,), (0,), (1,), (2,), (2,))


@pytest.mark.slow
@pytest.mark.slow
def test_strips_of_toy_designs_come_from_kept_genes_only():
    problem = get_problem("toy", teeth=3)
    space = problem.space
    for genome in product((True, False), repeat=space.n_genes):
        design = decode(space, genome)
        if design.mesh is None:
            continue
        genes = strip_genes(space, genome, design.mesh)
        assert genes is not None and len(genes) == design.mesh.n_strips
        kept = {g for g, bit in enumerate(genome) if bit}
        # a cleared gene's strips are deleted: no surviving strip comes from one
        assert all(g and set(g) <= kept for g in genes), (genome, genes)


def test_singular_vertices_by_kind():
    assert singular_kinds(pole_disc(4)) == {"interior": [], "boundary": [], "pole": [0]}
    # a 2 x 2 grid: its four corners have boundary valence 2, its centre is regular
    kinds = singular_kinds(grid(2, 2))
    assert len(kinds["boundary"]) == 4 and kinds["interior"] == kinds["pole"] == []


def test_faces_facing_the_light_are_brightest():
    xyz = np.array(
        [
            [0, 0, 0],
            [1, 0, 0],
            [1, 1, 0],
            [0, 1, 0],  # horizontal square
            [0, 0, 1],
            [0, 1, 1],
        ],
        dtype=float,
    )
    flat, upright = face_shades(xyz, [[0, 1, 2, 3], [0, 3, 5, 4]])  # upright: the x = 0 wall
    assert flat == pytest.approx(0.25 + 0.75 * LIGHT[2])
    assert upright == pytest.approx(0.25 + 0.75 * abs(LIGHT[0]))
    assert face_shades(xyz, [[3, 2, 1, 0]])[0] == pytest.approx(flat)  # either side lit


def test_the_topology_legend_names_genes_and_singularities():
    space = DesignSpace(pole_disc(4), ((0, 1), (2,), (3, 4)))
    problem = get_problem("toy")  # any evaluator: only the space is replaced
    item = rebuild_design(
        problem.__class__(problem.name, space, problem.evaluator, problem.objectives), "d", "111"
    )
    fig, ax = plt.subplots()
    draw_topology(ax, item)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    plt.close(fig)
    assert labels == ["gene 0", "gene 1", "gene 2", "pole (1)"]


@pytest.mark.slow
@pytest.mark.slow
def test_a_gridshell_design_picture(tmp_path):
    problem = get_problem("gridshell", target_faces=60)
    item = rebuild_design(problem, "full", "1" * problem.space.n_genes)
    assert item.note == "" and item.dense is not None and item.dense.n_vertices > 0
    path = design_figure_png(item, tmp_path / "d", "a title")
    assert path.suffix == ".png" and path.read_bytes()[:8] == PNG
    with pytest.raises(ValueError, match="not a string of 6 0/1 genes"):
        rebuild_design(problem, "x", "0101")


def test_a_toy_design_without_dense_geometry_says_so():
    item = rebuild_design(get_problem("toy", teeth=3), "t", "1" * 9)
    assert item.dense is None and "keeps no dense geometry" in item.note


TABLE = pd.DataFrame(
    {
        "design": ["a", "b", "c"],
        "genome": ["01", "10", "11"],
        "valid": [True, True, False],
        "pareto": [True, False, True],
        "f": [1.0, 2.0, np.nan],
    }
)


def test_explorer_data():
    data = explorer_data(TABLE, ["f"], {"f": "kN", "g": "m"}, ["a"])
    assert data["units"] == {"f": "kN"}
    assert [d["picture"] for d in data["designs"]] == ["design_a", None, None]
    # an invalid design is never on the front, and its missing values are null
    assert [d["pareto"] for d in data["designs"]] == [True, False, False]
    assert data["designs"][2]["metrics"] == {"f": None}
    with pytest.raises(ValueError, match="lacks the columns"):
        explorer_data(TABLE.drop(columns="pareto"), ["f"], {}, [])


def test_the_explorer_block_keeps_its_data_inside_its_script():
    block = explorer(TABLE, ["f"], {"f": "</script><b>"}, [])
    start = block.html.index('class="explorer-data">') + len('class="explorer-data">')
    end = block.html.index("</script>", start)
    assert json.loads(block.html[start:end])["units"] == {"f": "</script><b>"}
    assert "report.html" in block.markdown
