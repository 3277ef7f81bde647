"""Exceptions raised by grammar_evo."""


class GrammarEvoError(Exception):
    """Base class of every error raised by grammar_evo.

    Examples
    --------
    >>> issubclass(ge.MeshError, ge.GrammarEvoError), issubclass(ge.ConfigError, ValueError)
    (True, True)
    """


class MeshError(GrammarEvoError, ValueError):
    """A mesh is not a valid coarse quad mesh; the message names the face, edge or vertex.

    Examples
    --------
    >>> ge.QuadMesh([(0, 0), (1, 0), (1, 1)], [(0, 1, 2, 5)])
    Traceback (most recent call last):
        ...
    grammar_evo.errors.MeshError: face 0 (0, 1, 2, 5) has vertex index 5 out of range (3 vertices)
    """


class PolyedgeError(GrammarEvoError, ValueError):
    """A vertex path is not a valid polyedge for the requested rule."""


class ConfigError(GrammarEvoError, ValueError):
    """A configuration value is missing or not allowed; the message names the key.

    Examples
    --------
    >>> ge.parse_config({"name": "run"})
    Traceback (most recent call last):
        ...
    grammar_evo.errors.ConfigError: [problem] section is missing (it needs at least a name)
    """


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


class StoreError(GrammarEvoError):
    """A results store is damaged, truncated, read-only where it must be written, or not a
    store at all; the message names the file."""


class SearchLimitError(GrammarEvoError):
    """A search reached its work or time limit before it finished; the attributes hold what
    it had established by then (a partial result).

    Attributes
    ----------
    reason : str
        Which limit was reached, e.g. ``"max_nodes=1000 reached"``.
    lower_bound, upper_bound : int
        The best bounds on the sought value known when the search stopped.
    level : int
        The level being searched when the limit was reached (levels before it are complete).
    nodes : int
        Work units (candidate sets previewed or deleted, keys computed) done so far.
    seconds : float
        Elapsed wall time of the search.
    """

    def __init__(
        self,
        reason: str,
        lower_bound: int,
        upper_bound: int,
        level: int,
        nodes: int,
        seconds: float,
    ):
        super().__init__(
            f"search stopped at level {level} after {nodes} nodes and {seconds:.3g} s "
            f"({reason}): the value lies between {lower_bound} and {upper_bound}"
        )
        self.reason = reason
        self.lower_bound = lower_bound
        self.upper_bound = upper_bound
        self.level = level
        self.nodes = nodes
        self.seconds = seconds


class ExecutorError(GrammarEvoError, RuntimeError):
    """The tasks of a run cannot be carried out where they were sent (e.g. a Dask cluster that
    has had no worker for too long); the message says where and for how long."""
