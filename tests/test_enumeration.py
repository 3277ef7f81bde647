"""Exhaustive enumeration on small spaces whose outcome is known by hand."""

from dataclasses import dataclass

import numpy as np

from grammar_evo.design.groups import mirror, strip_groups
from grammar_evo.design.space import DesignSpace
from grammar_evo.mesh.primitives import grid
from grammar_evo.search.decoding import decode_all, evaluate_designs
from grammar_evo.search.executors import ProcessExecutor, SerialExecutor, make_executor
from tests.meshes import plus_shape


@dataclass(frozen=True)
class CountingEvaluation:
    metrics: dict
    valid: bool = True
    reason: str | None = None


@dataclass(frozen=True)
class FaceCount:
    """A stand-in evaluator: metrics are counts read off the mesh."""

    def evaluate(self, mesh):
        return CountingEvaluation(
            {"faces": float(mesh.n_faces), "singular": float(len(mesh.singularities))}
        )


def centred_grid(n, m):
    g = grid(n, m, size=(n, m))
    return g.with_vertices(g.vertices - [n / 2, m / 2, 0])


def test_grid_space_has_one_design():
    g = centred_grid(3, 3)
    space = DesignSpace(g, strip_groups(g, [mirror("x"), mirror("y")]))
    found = decode_all(space)
    # 16 genomes: 9 keep a column group and a row group (all reduce to one quad); 7 empty
    assert len(found.genomes) == 1
    (genomes,) = found.genomes.values()
    assert len(genomes) == 9 and genomes == sorted(genomes)
    assert sum(found.invalid.values()) == 7
    ((design, evaluation, _),) = evaluate_designs(space, FaceCount(), found)
    assert evaluation.metrics == {"faces": 1.0, "singular": 4.0}
    assert design.genome == tuple(bool(genomes[0] >> i & 1) for i in range(4))


def test_plus_shape_every_strip_its_own_group():
    m = plus_shape()
    space = DesignSpace(m, tuple((s,) for s in range(m.n_strips)))
    found = decode_all(space)
    assert sum(len(g) for g in found.genomes.values()) + sum(found.invalid.values()) == 64
    # the full plus shape is a design of its own, with its 12 boundary singularities
    results = evaluate_designs(space, FaceCount(), found)
    assert any(ev.metrics == {"faces": 5.0, "singular": 12.0} for _, ev, _ in results)


def square(x):
    return x * x


def test_process_executor_matches_serial():
    items = list(range(40))
    with ProcessExecutor(2) as ex:
        assert ex.map(square, items) == [x * x for x in items]
        assert sorted(ex.imap(square, items)) == [(x, x * x) for x in items]
    assert SerialExecutor().map(square, items) == [x * x for x in items]


def test_enumeration_is_identical_on_processes():
    m = plus_shape()
    space = DesignSpace(m, tuple((s,) for s in range(m.n_strips)))
    serial = decode_all(space)
    with make_executor("process", 2) as ex:
        parallel = decode_all(space, ex, chunk_size=5)
        assert parallel.genomes == serial.genomes and parallel.invalid == serial.invalid
        a = evaluate_designs(space, FaceCount(), serial)
        b = evaluate_designs(space, FaceCount(), parallel, ex)
    assert [x[1].metrics for x in a] == [x[1].metrics for x in b]
    assert np.all([x[0].key == y[0].key for x, y in zip(a, b, strict=True)])


def test_unique_designs_count_topologies_beside_design_keys():
    # two anchorings of one topology are two designs and one of the paper's designs
    from grammar_evo.search.decoding import DecodedChunk, UniqueDesigns

    found = UniqueDesigns()
    found.add(
        DecodedChunk(
            (
                (0, b"a", None, 3, b"t"),
                (1, b"b", None, 3, b"t"),
                (2, None, "the Euler characteristic changes", 0, None),
                (3, b"a", None, 4, b"t"),
                (4, b"c", None, 2, b"u"),
            )
        )
    )
    assert found.genomes == {b"a": [0, 3], b"b": [1], b"c": [4]}
    assert found.topology == {b"a": b"t", b"b": b"t", b"c": b"u"}
    assert found.n_topologies == 2
    assert found.invalid == {"the Euler characteristic changes": 1}
