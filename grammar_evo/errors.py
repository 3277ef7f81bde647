"""Exceptions raised by grammar_evo."""


class GrammarEvoError(Exception):
    """Base class of every error raised by grammar_evo."""


class MeshError(GrammarEvoError, ValueError):
    """A mesh is not a valid coarse quad mesh; the message names the face, edge or vertex."""


class PolyedgeError(GrammarEvoError, ValueError):
    """A vertex path is not a valid polyedge for the requested rule."""


class ConfigError(GrammarEvoError, ValueError):
    """A configuration value is missing or not allowed; the message names the key."""
