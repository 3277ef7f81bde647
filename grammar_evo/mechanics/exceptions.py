"""Errors of the frame solver."""

from __future__ import annotations

from grammar_evo.errors import GrammarEvoError


class FrameModelError(GrammarEvoError, ValueError):
    """A frame model or load array is invalid; the message names the node or element."""


class AnalysisError(GrammarEvoError):
    """The structure cannot be analysed (mechanism, buckling, divergence).

    Attributes
    ----------
    reason : str
        Human-readable cause, e.g. ``"mechanism: stiffness matrix is singular ..."``.
    """

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason
