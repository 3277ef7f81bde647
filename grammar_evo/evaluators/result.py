"""The outcome of evaluating one design."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from grammar_evo.evaluators.reasons import reason_class
from grammar_evo.geometry.dense import DenseMesh


def _frozen(mapping: Mapping | None) -> Mapping:
    return MappingProxyType(dict(mapping or {}))


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Metrics, validity and provenance of one evaluated design.

    Attributes
    ----------
    metrics : Mapping[str, float]
        Every metric of the evaluator, NaN when the design is invalid.
    valid : bool
    reason : str or None
        Why the design is invalid (``"stage: cause"``, with details such as face indices),
        None when valid; :attr:`reason_class` is its stable class.
    timings : Mapping[str, float]
        Seconds spent in each stage, in order, and ``"total"``.
    geometry : Mapping[str, DenseMesh]
        The dense mesh after each geometric stage, in order (as far as the evaluation got).
    info : Mapping[str, Any]
        Diagnostics: iterations, convergence, residuals, supports.
    """

    metrics: Mapping[str, float]
    valid: bool
    reason: str | None = None
    timings: Mapping[str, float] = field(default_factory=dict)
    geometry: Mapping[str, DenseMesh] = field(default_factory=dict)
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("metrics", "timings", "geometry", "info"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    def __reduce__(self):
        # mapping proxies do not pickle: rebuild from plain dicts (evaluations come back
        # from worker processes)
        return (
            Evaluation,
            (
                dict(self.metrics),
                self.valid,
                self.reason,
                dict(self.timings),
                dict(self.geometry),
                dict(self.info),
            ),
        )

    @property
    def reason_class(self) -> str | None:
        """The stable class of :attr:`reason` (see :mod:`grammar_evo.evaluators.reasons`)."""
        return reason_class(self.reason)

    @property
    def dense(self) -> DenseMesh | None:
        """The final dense mesh (None if densification failed)."""
        return next(reversed(self.geometry.values()), None) if self.geometry else None

    def objectives(self, names: Sequence[str]) -> np.ndarray:
        """The metrics ``names`` as an array (NaN for an invalid design).

        Raises
        ------
        KeyError
            If a name is not a metric of this evaluation.
        """
        missing = [n for n in names if n not in self.metrics]
        if missing:
            raise KeyError(f"no metric {missing[0]!r}; metrics are {list(self.metrics)}")
        return np.array([self.metrics[n] for n in names], dtype=float)
