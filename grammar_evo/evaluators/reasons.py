"""Stable classes of the reasons a genome or a design is invalid, for counting by cause.

A reason (``"stage: message"``, see :class:`grammar_evo.evaluators.result.Evaluation`, or a
decoding's reason) carries details — face, vertex and iteration counts — that make every
design's reason different. :func:`reason_class` maps it to a short code that is the same for
every design rejected for that cause; :data:`REASON_CLASSES` states the physical (or
topological) reason behind each code. An unknown message gets ``"<stage>-other"``, so a new
failure shows up as a class of its own rather than being folded into another.
"""

from __future__ import annotations

import re

REASON_CLASSES: dict[str, str] = {
    "mesh-invalid": "the strip deletions leave a non-manifold, disconnected or empty mesh",
    "mesh-boundaries": "the strip deletions change the number of boundaries",
    "mesh-euler": "the strip deletions change the Euler characteristic",
    "place-corners": "fewer coarse boundary vertices than supports (the boundary's corners)",
    "place-coincident": "two coarse boundary vertices land on the same boundary point",
    "place-order": "the coarse boundary vertices are not in order along the boundary",
    "place-other": "the boundary cannot be put on the curve",
    "relax-folded": "the relaxed pattern folds over itself (an inverted face): no surface "
    "can be built on it",
    "relax-concave": "the relaxed pattern keeps concave quads (rejected by reject_concave)",
    "relax-budget": "the relaxation did not reach its tolerance within its budget",
    "relax-singular": "the relaxation's equations are singular",
    "fdm-singular": "the force-density equations are singular (a part held by no support)",
    "fdm-other": "the form finding failed",
    "planarise-budget": "the planarisation did not reach its tolerance within its budget",
    "frame-mechanism": "the frame is a mechanism: a part of it has no support",
    "frame-second-order": "the second-order analysis did not converge (near buckling)",
    "frame-load": "the point load falls on no face of the mesh",
    "metric-nonfinite": "a metric is not finite",
    "objective-missing": "an objective is missing from the evaluator's metrics",
    "evaluator-error": "the evaluator raised an unexpected exception (a bug)",
}
"""Code → why a design of that class is invalid."""

_PATTERNS: tuple[tuple[str, str], ...] = (
    (r"^invalid mesh:", "mesh-invalid"),
    (r"^the number of boundaries changes", "mesh-boundaries"),
    (r"^the Euler characteristic changes", "mesh-euler"),
    (r"two curve corners have the same closest|fewer vertices than supports", "place-corners"),
    (r"land on the same point of the boundary curve", "place-coincident"),
    (r"not in order along it", "place-order"),
    (r"relaxation folded|folded faces", "relax-folded"),
    (r"concave faces", "relax-concave"),
    (r"relaxation did not reach its tolerance", "relax-budget"),
    (r"smoothing equations are singular", "relax-singular"),
    (r"force density equations are singular", "fdm-singular"),
    (r"planaris\w* did not reach|planaris\w* .*budget", "planarise-budget"),
    (r"mechanism", "frame-mechanism"),
    (r"second-order (analysis|iteration)", "frame-second-order"),
    (r"point load .* lies on no face", "frame-load"),
    (r"^metrics: .* is not finite|is not finite \(", "metric-nonfinite"),
    (r"^objective .* missing", "objective-missing"),
    (r"^evaluator raised", "evaluator-error"),
)
_COMPILED = tuple((re.compile(p), c) for p, c in _PATTERNS)
_STAGE = re.compile(r"^([a-z_]+): ")


def reason_class(reason: str | None) -> str | None:
    """Return the stable class code of an invalidity ``reason`` (None for None).

    Examples
    --------
    >>> from grammar_evo.evaluators.reasons import reason_class
    >>> reason_class("relax: relaxation left 3 concave faces (first: dense face 7 of coarse "
    ...              "face 2)")
    'relax-concave'
    >>> reason_class("frame: something new"), reason_class(None)
    ('frame-other', None)
    """
    if reason is None:
        return None
    for pattern, code in _COMPILED:
        if pattern.search(reason):
            return code
    stage = _STAGE.match(reason)
    return f"{stage.group(1) if stage else 'input'}-other"
