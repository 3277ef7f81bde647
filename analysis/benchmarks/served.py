"""Enumerated problems loaded for served searches: records, decodings, exact fronts, costs.

An enumeration stored under ``runs/out/<name>/enumeration`` gives every design's record and
every genome's design key. What a search also reads of a decoding — the decoded design's
strips and descriptors — is computed here once per design (its representative genome decoded
again) and kept beside the enumeration in ``served.pkl``, together with the CPU time those
decodes took (the decode cost a real search pays per genome).
"""

from __future__ import annotations

import pickle
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grammar_evo.design.pareto import non_dominated_mask
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.registry import get_problem
from grammar_evo.design.space import decode, parse_genome
from grammar_evo.search.cache import Decoded
from grammar_evo.search.store import Store, read_table

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "runs" / "out"

PROBLEMS = {
    "gridshell": ("gridshell", {}),
    "pillow": ("pillow", {}),
    **{f"scale{g}": ("scale", {"g": g}) for g in (8, 12, 16)},
    **{f"scale_gridshell{g}": ("scale_gridshell", {"g": g}) for g in (8, 12, 16)},
}
"""The enumerated problems: the paper's two and both scalable families at g = 8, 12, 16."""


@dataclass(frozen=True)
class Enumerated:
    """An enumerated problem ready to serve searches.

    ``decoded`` maps every genome with a design to its :class:`Decoded`; ``exact`` holds the
    keys of the exact Pareto designs; ``eval_seconds`` the sum of the recorded evaluation
    seconds of every valid design (what enumerating them costs) and ``decode_seconds`` the
    median CPU time of decoding and describing one genome.
    """

    name: str
    problem: DesignProblem
    records: dict
    decoded: dict
    exact: frozenset
    n_valid: int
    eval_seconds: float
    decode_seconds: float

    def objectives_of(self, keys) -> np.ndarray:
        """The objective rows of the designs ``keys`` (valid ones only)."""
        names = self.problem.objectives
        rows = [self.records[k].objectives(names) for k in keys if self.records[k].valid]
        return np.array(rows, dtype=float).reshape(-1, len(names))


def _descriptions(problem: DesignProblem, records: dict, path: Path) -> dict:
    """Key → (strips, descriptors, CPU seconds), from ``path`` or computed and stored there."""
    if path.exists():
        with path.open("rb") as f:
            return pickle.load(f)
    describe = problem.evaluator.descriptors
    out = {}
    for key, record in records.items():
        t0 = time.process_time()
        design = decode(problem.space, record.genome)
        features = () if design.mesh is None else describe(design.mesh)
        out[key] = (design.n_strips, features, time.process_time() - t0)
    with path.open("wb") as f:
        pickle.dump(out, f)
    return out


def load(name: str) -> Enumerated:
    """The enumerated problem ``name`` of :data:`PROBLEMS`.

    Raises
    ------
    ConfigError
        If its enumeration is not stored (run ``enumerate`` first).
    """
    family, params = PROBLEMS[name]
    problem = get_problem(family, **params)
    run_dir = OUT / name / "enumeration"
    with Store.open(run_dir, readonly=True) as store:
        records = store.records()
    described = _descriptions(problem, records, OUT / name / "served.pkl")
    genomes = read_table(run_dir, "genomes")
    decoded = {}
    for genome, key in zip(genomes["genome"], genomes["key"], strict=True):
        strips, features, _ = described[key]
        decoded[parse_genome(genome)] = Decoded(key, None, strips, tuple(features))
    valid = [k for k, r in records.items() if r.valid]
    F = np.array([records[k].objectives(problem.objectives) for k in valid])
    exact = frozenset(k for k, keep in zip(valid, non_dominated_mask(F), strict=True) if keep)
    return Enumerated(
        name=name,
        problem=problem,
        records=records,
        decoded=decoded,
        exact=exact,
        n_valid=len(valid),
        eval_seconds=sum(records[k].seconds for k in valid),
        decode_seconds=statistics.median(d[2] for d in described.values()),
    )
