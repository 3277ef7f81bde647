"""Evaluation records: what is kept of an evaluated design, and the task that makes one.

A record is small and plain (numbers, strings, a geometry summary), so it crosses process and
machine boundaries cheaply and is stored as is; the dense geometry of an evaluation stays in the
worker that computed it.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from grammar_evo.design.identity import design_id
from grammar_evo.design.space import Design, DesignSpace, Genome, as_genome, decode, genome_string
from grammar_evo.evaluators.reasons import reason_class
from grammar_evo.search.decoding import EvaluateTask

# attribute names under which evaluators may expose their dense geometry
_DENSE_ATTRIBUTES = ("dense", "dense_mesh", "geometry", "mesh")


@dataclass(frozen=True)
class Record:
    """An evaluated design.

    Attributes
    ----------
    key : bytes
        The design key (canonical key of the reduced mesh).
    genome : tuple of bool
        The genome that was decoded and evaluated.
    valid : bool
    reason : str or None
        Why the design is invalid (evaluator's reason, or a missing or non-finite objective).
    metrics : dict of str to float
    geometry : dict
        Counts and bounding boxes of the coarse and (where exposed) dense meshes.
    seconds : float
        Evaluation wall time in the worker.
    timings : dict of str to float
        The evaluator's stage timings.
    """

    key: bytes
    genome: Genome
    valid: bool
    reason: str | None
    metrics: dict[str, float]
    geometry: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def reason_class(self) -> str | None:
        """The stable class of :attr:`reason` (see :mod:`grammar_evo.evaluators.reasons`)."""
        return reason_class(self.reason)

    @property
    def design(self) -> str:
        """The short identifier of the design (as in the tables)."""
        return design_id(self.key)

    def objectives(self, names: Sequence[str]) -> tuple[float, ...]:
        """The objective values in ``names`` order (only meaningful for a valid record)."""
        return tuple(self.metrics[n] for n in names)


def _plain(value: Any) -> Any:
    """``value`` with numpy scalars and arrays turned into Python numbers and lists (JSON)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _bbox(xyz: np.ndarray) -> dict[str, list[float]]:
    xyz = np.asarray(xyz, dtype=float)
    if xyz.ndim != 2 or not len(xyz):
        return {}
    return {"min": [float(x) for x in xyz.min(axis=0)], "max": [float(x) for x in xyz.max(axis=0)]}


def geometry_summary(design: Design, evaluation: Any) -> dict[str, Any]:
    """Counts and bounding boxes of a design's coarse mesh and of its evaluation's geometry.

    An evaluation may provide its own summary (a ``geometry_summary`` dict or method); otherwise
    a dense mesh is looked for under ``dense``, ``dense_mesh``, ``geometry`` or ``mesh`` (any
    object with ``vertices`` and ``faces``).
    """
    mesh = design.mesh
    out: dict[str, Any] = {
        "coarse_vertices": mesh.n_vertices,
        "coarse_faces": mesh.n_faces,
        "coarse_strips": mesh.n_strips,
        "singularities": len(mesh.singularities),
        "poles": len(mesh.poles),
        "coarse_bbox": _bbox(mesh.vertices),
    }
    if design.topology is not None:
        # the isomorphism class alone (the paper's equality), beside the design key
        out["topology"] = design_id(design.topology)
    own = getattr(evaluation, "geometry_summary", None)
    if own is not None:
        out.update(_plain(own() if callable(own) else own))
        return out
    for name in _DENSE_ATTRIBUTES:
        dense = getattr(evaluation, name, None)
        if dense is not None and hasattr(dense, "vertices") and hasattr(dense, "faces"):
            out["dense_vertices"] = len(dense.vertices)
            out["dense_faces"] = len(dense.faces)
            out["dense_bbox"] = _bbox(dense.vertices)
            break
    return out


def check_objectives(metrics: dict, objectives: Sequence[str]) -> str | None:
    """Why ``metrics`` cannot be used as objectives (a missing or non-finite one), or None."""
    for name in objectives:
        if name not in metrics:
            return f"objective {name!r} missing from the evaluator's metrics"
        if not math.isfinite(metrics[name]):
            return f"objective {name!r} is not finite ({metrics[name]})"
    return None


@dataclass(frozen=True)
class RecordTask:
    """Decode a genome index, evaluate its design and return its :class:`Record` (picklable).

    Unlike :class:`~grammar_evo.search.decoding.EvaluateTask`, which it calls and which returns
    the raw ``(design, evaluation, seconds)``, it never lets an evaluator's error through.

    The design must be valid once decoded (the driver only sends those). An evaluator that
    raises yields an invalid record whose reason names the exception: one bad design never
    ends a run.
    """

    space: DesignSpace
    evaluator: Any
    objectives: tuple[str, ...]

    def __call__(self, index: int) -> Record:
        t0 = time.perf_counter()
        try:
            design, evaluation, seconds = EvaluateTask(self.space, self.evaluator)(index)
        except Exception as err:  # noqa: BLE001 - an evaluator failure is a design's reason
            design = decode(self.space, as_genome(index, self.space.n_genes))
            if design.key is None:
                raise ValueError(
                    f"genome {genome_string(design.genome)} is invalid "
                    f"({design.reason}); only valid designs are evaluated"
                ) from err
            where = traceback.extract_tb(err.__traceback__)[-1]
            reason = (
                f"evaluator raised {type(err).__name__}: {err} "
                f"({Path(where.filename).name}:{where.lineno})"
            )
            return Record(
                design.key,
                design.genome,
                False,
                reason,
                {},
                geometry_summary(design, None),
                time.perf_counter() - t0,
            )
        metrics = {str(k): float(v) for k, v in evaluation.metrics.items()}
        reason = None if evaluation.valid else (evaluation.reason or "invalid (no reason given)")
        if reason is None:
            reason = check_objectives(metrics, self.objectives)
        stages = getattr(evaluation, "timings", None) or {}
        timings = {str(k): float(v) for k, v in stages.items()}
        return Record(
            design.key,
            design.genome,
            reason is None,
            reason,
            metrics,
            geometry_summary(design, evaluation),
            seconds,
            timings,
        )
