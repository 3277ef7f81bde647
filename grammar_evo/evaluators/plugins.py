"""A user's own evaluator: ``"package.module:name"``, or ``":name"`` registered by a plug-in
package under the entry-point group ``grammar_evo.evaluators``.

The named object is one of: an :class:`~grammar_evo.evaluators.core.Evaluator` subclass or any
class whose instances have ``evaluate(mesh)`` (built with the config's ``evaluator_params``);
or a function ``f(mesh, **params)`` returning a mapping of metric names to numbers. Either way
it is wrapped in a :class:`PluginEvaluator`, which turns an exception, a non-finite metric or a
missing metric into an invalid design with its reason: a user's code never stops a run.
"""

from __future__ import annotations

import importlib
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import Any

from grammar_evo.errors import ConfigError
from grammar_evo.evaluators.descriptors import mesh_features
from grammar_evo.evaluators.result import Evaluation
from grammar_evo.mesh.quadmesh import QuadMesh

GROUP = "grammar_evo.evaluators"


def resolve(reference: str, where: str = "[problem] evaluator") -> Any:
    """Return the object ``reference`` names (``"module:name"`` or ``":entry_point"``).

    Raises
    ------
    ConfigError
        Naming ``where``, if the module cannot be imported or has no such name, or no plug-in
        registers the entry point.
    """
    module, _, name = reference.partition(":")
    if not name:
        raise ConfigError(f"{where} must be 'package.module:name' or ':name', got {reference!r}")
    if not module:
        found = {ep.name: ep for ep in entry_points(group=GROUP)}
        if name not in found:
            raise ConfigError(
                f"{where}: no evaluator {name!r} is registered under the "
                f"entry-point group {GROUP!r} (registered: {sorted(found)})"
            )
        try:
            return found[name].load()
        except Exception as err:  # a plug-in's import error is its own: report it, whatever
            raise ConfigError(
                f"{where}: loading the plug-in {name!r} failed: {type(err).__name__}: {err}"
            ) from err
    try:
        target = importlib.import_module(module)
    except Exception as err:  # an import error of the user's module, whatever it is
        raise ConfigError(
            f"{where}: cannot import {module!r}: {type(err).__name__}: {err}"
        ) from err
    obj = target
    for part in name.split("."):
        if not hasattr(obj, part):
            raise ConfigError(f"{where}: module {module!r} has no {name!r}")
        obj = getattr(obj, part)
    return obj


@dataclass(frozen=True)
class _Config:
    reference: str
    params: Mapping = field(default_factory=dict)
    target_faces: int | None = None


class PluginEvaluator:
    """An evaluator named by reference, checked on every call.

    Picklable (worker processes re-import the reference). ``metric_names`` are those the
    first evaluation of the problem's supermesh returned (see :func:`probe`).
    """

    def __init__(
        self,
        reference: str,
        params: Mapping | None = None,
        metric_names: tuple[str, ...] = (),
        target_faces: int | None = None,
    ):
        self.config = _Config(reference, dict(params or {}), target_faces)
        self.metric_names = tuple(metric_names)
        self._call: Callable[[QuadMesh], Any] | None = None

    def __getstate__(self) -> dict:
        return {"config": self.config, "metric_names": self.metric_names}

    def __setstate__(self, state: dict) -> None:
        self.config, self.metric_names, self._call = state["config"], state["metric_names"], None

    def _target(self) -> Callable[[QuadMesh], Any]:
        if self._call is None:
            obj = resolve(self.config.reference)
            params = dict(self.config.params)
            if isinstance(obj, type):
                try:
                    instance = obj(**params)
                except Exception as err:  # the user's constructor: report whatever it raised
                    raise ConfigError(
                        f"[problem] evaluator {self.config.reference!r}: "
                        f"{obj.__name__}(**evaluator_params) raised "
                        f"{type(err).__name__}: {err}"
                    ) from err
                self._call = instance.evaluate if hasattr(instance, "evaluate") else instance
            elif callable(obj):
                self._call = lambda mesh: obj(mesh, **params)
            else:
                raise ConfigError(
                    f"[problem] evaluator {self.config.reference!r} is neither a "
                    f"class nor a function, got {type(obj).__name__}"
                )
        return self._call

    def raw(self, mesh: QuadMesh) -> dict[str, float]:
        """The metrics of ``mesh`` as the user's code returns them, checked to be a mapping
        of names to finite numbers.

        Raises
        ------
        ValueError
            If the result is invalid, not a mapping, or a metric is not a finite number.
        Exception
            Whatever the user's code raises.
        """
        out = self._target()(mesh)
        if hasattr(out, "valid") and hasattr(out, "metrics"):
            if not out.valid:
                raise ValueError(f"invalid: {getattr(out, 'reason', None) or 'no reason'}")
            out = out.metrics
        if not isinstance(out, Mapping):
            raise ValueError(f"returned {type(out).__name__}, not a mapping of metrics")
        metrics = {}
        for name, value in out.items():
            try:
                number = float(value)
            except (TypeError, ValueError) as err:
                raise ValueError(f"metric {name!r} is not a number: {value!r}") from err
            if not math.isfinite(number):
                raise ValueError(f"metric {name!r} is not finite ({number})")
            metrics[str(name)] = number
        return metrics

    def evaluate(self, mesh: QuadMesh) -> Evaluation:
        """Return the evaluation of ``mesh``: invalid, with the reason, when the user's code
        raises, returns a non-finite metric or lacks one of ``metric_names``."""
        start = time.perf_counter()
        reason = None
        metrics: dict[str, float] = {}
        try:
            metrics = self.raw(mesh)
            missing = [n for n in self.metric_names if n not in metrics]
            if missing:
                reason = f"evaluator: no metric {missing[0]!r} (returned {sorted(metrics)})"
        except ConfigError:
            raise
        except Exception as err:  # the user's code: any failure marks this design invalid
            reason = f"evaluator: {type(err).__name__}: {err}"
        valid = reason is None
        values = {n: metrics[n] if valid else math.nan for n in self.metric_names}
        return Evaluation(
            metrics=values,
            valid=valid,
            reason=reason,
            timings={"total": time.perf_counter() - start},
        )

    def __call__(self, mesh: QuadMesh) -> Evaluation:
        return self.evaluate(mesh)

    def descriptors(self, mesh: QuadMesh) -> tuple[int, ...]:
        """Cheap counts of ``mesh`` for surrogate-assisted search."""
        return mesh_features(mesh, self.config.target_faces)

    def __repr__(self) -> str:
        return f"PluginEvaluator({self.config.reference!r})"


def probe(
    reference: str, params: Mapping | None, mesh: QuadMesh, target_faces: int | None = None
) -> PluginEvaluator:
    """Build the plug-in evaluator and learn its metric names from one evaluation of ``mesh``
    (the problem's supermesh), before any run starts.

    Raises
    ------
    ConfigError
        Naming ``[problem] evaluator``, if it cannot be loaded, raises on ``mesh`` or returns
        no metric, or a metric that is not a finite number.
    """
    evaluator = PluginEvaluator(reference, params, (), target_faces)
    try:
        metrics = evaluator.raw(mesh)
    except ConfigError:
        raise
    except Exception as err:  # the user's code, on the supermesh: refuse before the run
        raise ConfigError(
            f"[problem] evaluator {reference!r} fails on the supermesh: {type(err).__name__}: {err}"
        ) from err
    if not metrics:
        raise ConfigError(f"[problem] evaluator {reference!r} returned no metric")
    return PluginEvaluator(reference, params, tuple(metrics), target_faces)
