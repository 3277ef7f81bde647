"""Work and time limits of the algebra's searches, with progress reports.

A :class:`Budget` counts the work units of one search (candidate sets previewed or deleted,
keys computed); it stops the search with :class:`~grammar_evo.errors.SearchLimitError` at its
limit, carrying the bounds the search had established, and reports :class:`SearchProgress`
to a callback so that a command line can show how far the search has got.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from grammar_evo.errors import SearchLimitError


@dataclass(frozen=True)
class SearchProgress:
    """Counts a search reports to its ``progress`` callback.

    Attributes
    ----------
    level, n_levels : int
        The level being searched (deletions from the smaller mesh) and how many there are.
    nodes : int
        Work units done: candidate sets previewed or deleted, and keys computed.
    seconds : float
        Wall time since the search started.
    lower_bound, upper_bound : int
        The bounds on the distance known so far.
    """

    level: int
    n_levels: int
    nodes: int
    seconds: float
    lower_bound: int
    upper_bound: int


@dataclass
class Budget:
    """The work and time limits of one search, its counts and its progress callback.

    :meth:`tick` counts work units; it raises :class:`~grammar_evo.errors.SearchLimitError`
    (with the bounds set by the caller for the current level) rather than exceed
    ``max_nodes`` or ``max_seconds``, and calls ``progress`` every ``every`` units.
    """

    max_nodes: int | None = None
    max_seconds: float | None = None
    progress: Callable[[SearchProgress], None] | None = None
    every: int = 1000
    level: int = 0
    n_levels: int = 0
    lower_bound: int = 0
    upper_bound: int = 0
    nodes: int = 0
    start: float = field(default_factory=time.monotonic)

    def __post_init__(self) -> None:
        if self.max_nodes is not None and self.max_nodes < 0:
            raise ValueError(f"max_nodes must be >= 0, got {self.max_nodes}")
        if self.max_seconds is not None and not self.max_seconds >= 0:
            raise ValueError(f"max_seconds must be >= 0, got {self.max_seconds}")
        if self.every < 1:
            raise ValueError(f"every must be >= 1, got {self.every}")

    @property
    def seconds(self) -> float:
        return time.monotonic() - self.start

    def snapshot(self) -> SearchProgress:
        """The current counts."""
        return SearchProgress(
            self.level, self.n_levels, self.nodes, self.seconds, self.lower_bound, self.upper_bound
        )

    def report(self) -> None:
        """Call the progress callback, if any, with the current counts."""
        if self.progress is not None:
            self.progress(self.snapshot())

    def tick(self) -> None:
        """Count one work unit, or raise SearchLimitError when a limit is reached."""
        if self.max_nodes is not None and self.nodes >= self.max_nodes:
            self._stop(f"max_nodes={self.max_nodes} reached")
        if self.max_seconds is not None and self.seconds >= self.max_seconds:
            self._stop(f"max_seconds={self.max_seconds:g} reached")
        self.nodes += 1
        if self.progress is not None and self.nodes % self.every == 0:
            self.report()

    def _stop(self, reason: str) -> None:
        raise SearchLimitError(
            reason, self.lower_bound, self.upper_bound, self.level, self.nodes, self.seconds
        )
