"""Topological similarity of a set of designs: the matrix of pairwise strip distances
(:func:`grammar_evo.algebra.distance.distance`) and a planar layout of it by classical
multidimensional scaling, like the triangular arrangement of the paper's Fig. 23."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from grammar_evo.algebra.distance import distance
from grammar_evo.mesh.isomorphism import canonical_key
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.search.executors import Executor, SerialExecutor


def pair_key(a: bytes, b: bytes) -> tuple[bytes, bytes]:
    """The order-free key of a pair of canonical mesh keys."""
    return (a, b) if a <= b else (b, a)


@dataclass(frozen=True)
class DistanceMatrix:
    """Pairwise distances of meshes.

    Attributes
    ----------
    matrix : ndarray
        Symmetric (n, n) integer distances, zero diagonal.
    keys : tuple of bytes
        The canonical key of each mesh (isomorphic meshes share one and are at distance 0).
    pairs : dict
        :func:`pair_key` → distance, for every pair known: pass it back as ``known`` to a
        later call to skip those pairs.
    computed : int
        Number of distances computed by this call (the others were known or trivial).
    """

    matrix: np.ndarray
    keys: tuple[bytes, ...]
    pairs: Mapping[tuple[bytes, bytes], int] = field(repr=False)
    computed: int


@dataclass(frozen=True)
class _PairDistance:
    """A picklable task: the distance of one pair of meshes."""

    fast: bool = True

    def __call__(self, pair: tuple[QuadMesh, QuadMesh]) -> int:
        return distance(pair[0], pair[1], fast=self.fast).distance


def distance_matrix(
    meshes: Sequence[QuadMesh],
    known: Mapping | None = None,
    max_pairs: int | None = None,
    executor: Executor | None = None,
    fast: bool = True,
) -> DistanceMatrix:
    """Return the pairwise topological distances of ``meshes``.

    Each isomorphism class is compared once; pairs in ``known`` (a previous result's
    ``pairs``) are not recomputed. A distance costs from milliseconds to seconds (the pillow
    designs: up to ~7 s), so ``max_pairs`` guards against an unexpectedly long call and
    ``executor`` spreads the pairs over workers.

    Raises
    ------
    TypeError
        If an input is not a QuadMesh.
    ValueError
        If the meshes differ in number of boundaries (the distance is defined within one
        space), or more than ``max_pairs`` distances would have to be computed.
    """
    meshes = list(meshes)
    for i, m in enumerate(meshes):
        if not isinstance(m, QuadMesh):
            raise TypeError(f"mesh {i} is a {type(m).__name__}, not a QuadMesh")
    for i, m in enumerate(meshes):
        if m.n_boundaries != meshes[0].n_boundaries:
            raise ValueError(
                f"mesh {i} has {m.n_boundaries} boundaries but mesh 0 has "
                f"{meshes[0].n_boundaries}: distances need equal boundary counts"
            )
    keys = tuple(canonical_key(m) for m in meshes)
    pairs = dict(known or {})
    first = {}
    for i, k in enumerate(keys):
        first.setdefault(k, i)
    todo = [pair_key(a, b) for a, b in combinations(first, 2) if pair_key(a, b) not in pairs]
    if max_pairs is not None and len(todo) > max_pairs:
        raise ValueError(
            f"{len(todo)} distances to compute for {len(meshes)} meshes "
            f"({len(first)} distinct), more than max_pairs = {max_pairs}"
        )
    results = (executor or SerialExecutor()).map(
        _PairDistance(fast), [(meshes[first[a]], meshes[first[b]]) for a, b in todo]
    )
    pairs.update(zip(todo, results, strict=True))
    n = len(meshes)
    matrix = np.zeros((n, n), dtype=int)
    for i, j in combinations(range(n), 2):
        if keys[i] != keys[j]:
            matrix[i, j] = matrix[j, i] = pairs[pair_key(keys[i], keys[j])]
    return DistanceMatrix(matrix, keys, pairs, len(todo))


def check_distances(D) -> np.ndarray:
    """Return ``D`` as a float array after checking it is a square, symmetric, finite,
    non-negative matrix with a zero diagonal.

    Raises
    ------
    ValueError
        Naming the first property that fails.
    """
    D = np.asarray(D, dtype=float)
    if D.ndim != 2 or D.shape[0] != D.shape[1]:
        raise ValueError(f"a distance matrix must be square, got shape {D.shape}")
    if not np.all(np.isfinite(D)):
        raise ValueError("the distance matrix has non-finite entries")
    if np.any(D < 0):
        raise ValueError("the distance matrix has negative entries")
    if np.any(np.diag(D) != 0):
        raise ValueError("the distance matrix has a non-zero diagonal")
    if not np.allclose(D, D.T):
        raise ValueError("the distance matrix is not symmetric")
    return D


def classical_mds(D, dim: int = 2) -> np.ndarray:
    """Return (n, dim) coordinates whose Euclidean distances approximate ``D`` (Torgerson's
    classical scaling: the top eigenvectors of the double-centred squared distances).

    Exact for distances of points in ``dim`` dimensions, up to a rigid motion. Directions
    with non-positive eigenvalues (non-Euclidean parts of ``D``) get zero coordinates. Each
    axis's sign is fixed (its largest-magnitude coordinate positive), so layouts are
    reproducible.

    Raises
    ------
    ValueError
        If ``D`` is not a distance matrix or ``dim`` is not positive.
    """
    D = check_distances(D)
    if dim < 1:
        raise ValueError(f"dim must be positive, got {dim}")
    n = len(D)
    J = np.eye(n) - 1.0 / n
    B = -0.5 * J @ (D**2) @ J
    values, vectors = np.linalg.eigh((B + B.T) / 2)
    top = np.argsort(values)[::-1][:dim]
    values, vectors = np.clip(values[top], 0.0, None), vectors[:, top]
    signs = np.sign(vectors[np.abs(vectors).argmax(axis=0), np.arange(vectors.shape[1])])
    X = vectors * signs * np.sqrt(values)
    if X.shape[1] < dim:  # fewer points than dimensions
        X = np.hstack([X, np.zeros((n, dim - X.shape[1]))])
    return X
