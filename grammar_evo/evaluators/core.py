"""The evaluator interface: a design (coarse mesh) in, an :class:`Evaluation` out.

Like pymoo's problems, the public :meth:`Evaluator.evaluate` does the bookkeeping — timing
each stage, turning a failure of the design into an invalid result with its reason — and calls
the protected :meth:`Evaluator._do` that subclasses implement. An evaluator is configured once
by a frozen config given to its constructor; evaluation is a pure, deterministic function of
the coarse mesh and that config.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Any, ClassVar

import numpy as np

from grammar_evo.errors import GrammarEvoError
from grammar_evo.evaluators.anchoring import PlanAnchors
from grammar_evo.evaluators.descriptors import mesh_features
from grammar_evo.evaluators.result import Evaluation
from grammar_evo.geometry.dense import DenseMesh
from grammar_evo.mesh.quadmesh import QuadMesh
from grammar_evo.runtime import one_blas_thread


class InvalidDesign(GrammarEvoError):
    """Raised inside :meth:`Evaluator._do` when a design cannot be evaluated; the message is
    the reason reported in its :class:`Evaluation`."""


_DESIGN_FAILURES = (GrammarEvoError, np.linalg.LinAlgError, ArithmeticError)
"""What marks a design invalid instead of propagating: the package's errors (geometry,
analysis, mesh), singular linear algebra and arithmetic failures. Anything else is a bug."""


class Stages:
    """The record of one evaluation: time, geometry and diagnostics of each stage."""

    def __init__(self) -> None:
        self.timings: dict[str, float] = {}
        self.geometry: dict[str, DenseMesh] = {}
        self.info: dict[str, Any] = {}
        self.current: str | None = None

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Time the enclosed block as stage ``name`` (times of a repeated name add up)."""
        self.current = name
        start = time.perf_counter()
        try:
            yield
        finally:
            self.timings[name] = self.timings.get(name, 0.0) + time.perf_counter() - start

    def keep(self, name: str, mesh: DenseMesh) -> None:
        """Record the dense mesh after stage ``name``."""
        self.geometry[name] = mesh


class Evaluator(ABC):
    """Base of the structural evaluators.

    Subclasses set :attr:`metric_names` (and :attr:`units`) and implement :meth:`_do`.
    """

    metric_names: ClassVar[tuple[str, ...]] = ()
    units: ClassVar[Mapping[str, str]] = {}

    def __init__(self, config: Any):
        self.config = config

    def evaluate(self, mesh: QuadMesh) -> Evaluation:
        """Return the evaluation of the design ``mesh``; a design that cannot be evaluated
        gives an invalid result with its reason, never an exception.

        Raises
        ------
        TypeError
            If ``mesh`` is not a :class:`~grammar_evo.mesh.quadmesh.QuadMesh`.
        """
        if not isinstance(mesh, QuadMesh):
            raise TypeError(f"evaluate needs a QuadMesh, got {type(mesh).__name__}")
        stages = Stages()
        start = time.perf_counter()
        reason = None
        metrics: dict[str, float] = {}
        try:
            with np.errstate(all="ignore"), one_blas_thread():
                metrics = self._do(mesh, stages)
            missing = [n for n in self.metric_names if n not in metrics]
            if missing:
                raise RuntimeError(f"{type(self).__name__}._do gave no metric {missing[0]!r}")
            bad = [n for n in self.metric_names if not np.isfinite(metrics[n])]
            if bad:
                reason = f"metrics: {bad[0]} is not finite ({metrics[bad[0]]})"
        except _DESIGN_FAILURES as err:
            reason = f"{stages.current or 'input'}: {err}"
        stages.timings["total"] = time.perf_counter() - start
        valid = reason is None
        values = {n: float(metrics[n]) if valid else float("nan") for n in self.metric_names}
        return Evaluation(
            metrics=values,
            valid=valid,
            reason=reason,
            timings=stages.timings,
            geometry=stages.geometry,
            info=stages.info,
        )

    def __call__(self, mesh: QuadMesh) -> Evaluation:
        return self.evaluate(mesh)

    def descriptors(self, mesh: QuadMesh) -> tuple[int, ...]:
        """Cheap counts of the design ``mesh``, known before its evaluation (see
        :func:`grammar_evo.evaluators.descriptors.mesh_features`), for surrogate-assisted search."""
        return mesh_features(mesh, getattr(self.config, "target_faces", None))

    def anchors(self, mesh: QuadMesh) -> np.ndarray | None:
        """Return the vertex labellings of ``mesh`` that tie it to the problem's features, one
        row per symmetry of the problem, or None (the mesh's topology is all that matters).

        The design key is the mesh's canonical key with these labels as extra vertex colours
        (:func:`grammar_evo.mesh.isomorphism.anchored_key`), so two designs share a key
        exactly when this evaluator sees the same structure. The default labels the coarse
        vertices put on the corners of ``config.boundary`` (see
        :mod:`grammar_evo.evaluators.anchoring`); an evaluator placing designs otherwise
        overrides it.
        """
        if "_plan_anchors" not in self.__dict__:
            self._plan_anchors = PlanAnchors.of(self.config)
        return None if self._plan_anchors is None else self._plan_anchors.labellings(mesh)

    @abstractmethod
    def _do(self, mesh: QuadMesh, stages: Stages) -> dict[str, float]:
        """Evaluate ``mesh``, timing each stage with ``stages.stage(name)`` and keeping its
        geometry with ``stages.keep``; return the metrics.

        Raises
        ------
        InvalidDesign, GrammarEvoError
            When the design cannot be evaluated (the message becomes its reason).
        """

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.config!r})"
