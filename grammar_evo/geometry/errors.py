"""The exception of a design whose geometry cannot be built."""

from grammar_evo.errors import GrammarEvoError


class GeometryError(GrammarEvoError, ValueError):
    """A design's geometry is unusable (boundary out of order, inverted faces, singular
    equations); the message says why and names the vertex or face at fault."""
