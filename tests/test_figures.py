"""Figures write non-empty PNG and SVG files; the similarity matrix of grids against a
closed formula; classical MDS recovers planar configurations."""

import matplotlib
import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.figures import anytime_curves, parallel_coordinates, scatter_matrix, similarity_map
from analysis.similarity import check_distances, classical_mds, distance_matrix
from grammar_evo.mesh.primitives import annulus, grid

PNG = b"\x89PNG\r\n\x1a\n"


def assert_figure(paths, stem):
    assert [p.suffix for p in paths] == [".png", ".svg"]
    assert all(p.stem == stem and p.stat().st_size > 1000 for p in paths)
    assert paths[0].read_bytes()[:8] == PNG
    assert "<svg" in paths[1].read_text()


TABLE = pd.DataFrame(
    {
        "key": [b"\x01", b"\x02", b"\x03", b"\x04", b"\x05"],
        "design": ["d1", "d2", "d3", "d4", "d5"],
        "valid": [True, True, True, True, False],
        "f": [1.0, 2.0, 3.0, 3.0, np.nan],
        "g": [3.0, 2.0, 1.0, 3.0, np.nan],
        "h": [1.0, 1.0, 2.0, 2.0, np.nan],
    }
)


@pytest.mark.slow
def test_scatter_matrix(tmp_path):
    assert_figure(
        scatter_matrix(
            TABLE, ["f", "g", "h"], ["01", "02", "03"], [b"\x01", b"\x04"], tmp_path / "m"
        ),
        "m",
    )
    # several found fronts, no exact front, two objectives
    paths = scatter_matrix(
        TABLE, ["f", "g"], None, {"ga": ["01"], "rs": ["02", "03"]}, tmp_path / "sub" / "two.png"
    )
    assert_figure(paths, "two")
    with pytest.raises(ValueError, match="lacks the columns"):
        scatter_matrix(TABLE, ["f", "nope"], None, [], tmp_path / "x")


def svg_text(paths):
    return paths[1].read_text()


@pytest.mark.slow
def test_scatter_matrix_names_designs_gives_units_and_no_absent_front(tmp_path):
    with matplotlib.rc_context({"svg.fonttype": "none"}):  # text as text, to be read back
        alone = svg_text(
            scatter_matrix(TABLE, ["f", "g"], None, [b"\x01"], tmp_path / "n", units={"f": "kN"})
        )
        exact = svg_text(scatter_matrix(TABLE, ["f", "g"], ["01"], [b"\x01"], tmp_path / "e"))
    # every valid design named, not the invalid d5
    assert all(f">{d}<" in alone for d in ("d1", "d2", "d3", "d4")) and ">d5<" not in alone
    assert "f [kN]" in alone and "g [?]" in alone
    assert "exact front" not in alone and "exact front: 1" in exact


def test_parallel_coordinates_axes_have_units_and_ranges(tmp_path):
    with matplotlib.rc_context({"svg.fonttype": "none"}):
        text = svg_text(
            parallel_coordinates(TABLE, ["f", "g"], tmp_path / "u", units={"f": "m", "g": "J"})
        )
    assert "f [m]" in text and "g [J]" in text and "1 to 3" in text


@pytest.mark.slow
def test_parallel_coordinates(tmp_path):
    assert_figure(parallel_coordinates(TABLE, ["f", "g", "h"], tmp_path / "p"), "p")
    flagged = TABLE.assign(pareto=[True, False, False, False, False])
    assert_figure(parallel_coordinates(flagged, ["f", "g"], tmp_path / "q"), "q")


@pytest.mark.slow
def test_anytime_curves(tmp_path):
    rows = [
        {
            "method": m,
            "seed": s,
            "budget": b,
            "hv_ratio": min(1, b / (5 + s)),
            "igd_plus": np.inf if b == 1 else 1 / b,
            "epsilon": 1 / b,
            "recall": b / 10,
        }
        for m in ("ga", "rs")
        for s in range(3)
        for b in range(1, 11)
    ]
    assert_figure(anytime_curves(pd.DataFrame(rows), tmp_path / "a", enumeration=10), "a")
    with pytest.raises(ValueError, match="lack the columns"):
        anytime_curves(pd.DataFrame(rows).drop(columns="recall"), tmp_path / "b")


def test_similarity_map(tmp_path):
    D = np.array([[0, 1, 1, 2], [1, 0, 2, 1], [1, 2, 0, 1], [2, 1, 1, 0]])
    paths = similarity_map(
        D,
        ["sub", "A", "B", "super"],
        {0: "submesh", 1: "input", 2: "input", 3: "supermesh"},
        tmp_path / "s",
    )
    assert_figure(paths, "s")
    with pytest.raises(ValueError, match="labels"):
        similarity_map(D, ["a"], None, tmp_path / "t")
    with pytest.raises(ValueError, match="outside"):
        similarity_map(D, list("abcd"), {7: "input"}, tmp_path / "t")


def grid_distance(a, b):
    """Strips are columns and rows: a common submesh of two grids is the smaller grid in
    either orientation, so d = min(|a1 - b1| + |a2 - b2|, |a1 - b2| + |a2 - b1|)."""
    return min(abs(a[0] - b[0]) + abs(a[1] - b[1]), abs(a[0] - b[1]) + abs(a[1] - b[0]))


SIZES = [(1, 1), (1, 2), (2, 1), (1, 3), (2, 2), (2, 3)]


def test_distance_matrix_of_grids():
    meshes = [grid(*s) for s in SIZES]
    dm = distance_matrix(meshes)
    want = np.array([[grid_distance(a, b) for b in SIZES] for a in SIZES])
    assert np.array_equal(dm.matrix, want)
    # grid(1, 2) and grid(2, 1) are isomorphic: one class, 5 classes, 10 pairs
    assert dm.keys[1] == dm.keys[2] and dm.computed == 10
    again = distance_matrix(meshes[::-1], known=dm.pairs, max_pairs=0)
    assert again.computed == 0 and np.array_equal(again.matrix, want[::-1, ::-1])


def test_distance_matrix_guards():
    meshes = [grid(*s) for s in SIZES]
    with pytest.raises(ValueError, match="max_pairs"):
        distance_matrix(meshes, max_pairs=3)
    with pytest.raises(ValueError, match="boundaries"):
        distance_matrix([grid(1, 1), annulus(4, 1)])
    with pytest.raises(TypeError, match="not a QuadMesh"):
        distance_matrix([grid(1, 1), "grid"])


def pairwise(X):
    return np.linalg.norm(X[:, None, :] - X[None, :, :], axis=2)


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(-20, 20), st.integers(-20, 20)), min_size=2, max_size=9, unique=True
    )
)
def test_mds_recovers_planar_distances(points):
    X = np.array(points, dtype=float)
    Y = classical_mds(pairwise(X), 2)
    assert Y.shape == (len(X), 2)
    assert np.allclose(pairwise(Y), pairwise(X), atol=1e-6)


def test_mds_of_a_triangle_and_of_non_euclidean_distances():
    # a 3-4-5 right triangle: side lengths preserved
    D = np.array([[0, 3, 4], [3, 0, 5], [4, 5, 0]], dtype=float)
    assert np.allclose(pairwise(classical_mds(D)), D)
    # a square's corners (sides 1, diagonals sqrt 2) in 3 dimensions: the third axis is empty
    S = pairwise(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float))
    Y = classical_mds(S, 3)
    assert np.allclose(Y[:, 2], 0) and np.allclose(pairwise(Y), S)
    # the path metric of a 4-cycle (diagonals 2) is not Euclidean: MDS still returns points
    C = np.array([[0, 1, 2, 1], [1, 0, 1, 2], [2, 1, 0, 1], [1, 2, 1, 0]], dtype=float)
    assert np.all(np.isfinite(classical_mds(C)))


@pytest.mark.parametrize(
    "D, match",
    [
        (np.zeros((2, 3)), "square"),
        (np.array([[0, -1], [-1, 0]]), "negative"),
        (np.array([[1, 1], [1, 0]]), "diagonal"),
        (np.array([[0, 1], [2, 0]]), "symmetric"),
        (np.array([[0, np.inf], [np.inf, 0]]), "non-finite"),
    ],
)
def test_bad_distance_matrices(D, match):
    with pytest.raises(ValueError, match=match):
        check_distances(D)


def test_similarity_map_of_real_distances(tmp_path):
    # inputs grid(1, 3) and grid(2, 2), their submesh grid(1, 2), supermesh grid(2, 3)
    meshes = [grid(1, 2), grid(1, 3), grid(2, 2), grid(2, 3), grid(1, 1), grid(3, 3)]
    dm = distance_matrix(meshes)
    assert dm.matrix[1, 2] == 2 and dm.matrix[0, 1] + dm.matrix[0, 2] == 2
    marks = {0: "submesh", 1: "input", 2: "input", 3: "supermesh"}
    paths = similarity_map(
        dm.matrix, ["sub", "A", "B", "super", "1x1", "3x3"], marks, tmp_path / "g"
    )
    assert_figure(paths, "g")
