"""Exceptions raised by grammar_evo."""


class GrammarEvoError(Exception):
    """Base class of every error raised by grammar_evo."""


class MeshError(GrammarEvoError, ValueError):
    """A mesh is not a valid coarse quad mesh; the message names the face, edge or vertex."""


class PolyedgeError(GrammarEvoError, ValueError):
    """A vertex path is not a valid polyedge for the requested rule."""


class ConfigError(GrammarEvoError, ValueError):
    """A configuration value is missing or not allowed; the message names the key."""


class GeometryError(GrammarEvoError, ValueError):
    """A design's geometry is unusable (boundary out of order, inverted faces, singular
    equations); the message says why and names the vertex or face at fault."""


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
