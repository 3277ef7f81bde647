"""Progress bars (tqdm on stderr): generations, evaluations and the best-so-far counts."""

from __future__ import annotations

import sys


class Progress:
    """Receives a run's progress; this base class ignores it (quiet runs, tests)."""

    def start(self, label: str, generations: int | None = None,
              evaluations: int | None = None) -> None:
        """A run starts; the totals are known when a termination sets them."""

    def evaluated(self) -> None:
        """One evaluation completed."""

    def generation(self, n: int, unique: int, valid: int, front: int) -> None:
        """Generation ``n`` completed with these counts so far."""

    def close(self) -> None:
        """The run ended."""


class BarProgress(Progress):
    """Two tqdm bars on stderr: generations (with the counts) and evaluations."""

    def __init__(self):
        self._bars: list = []

    def start(self, label, generations=None, evaluations=None):
        from tqdm import tqdm

        self.close()
        self._gens = tqdm(total=generations, desc=f"{label} generations", unit="gen",
                          file=sys.stderr, position=0, dynamic_ncols=True)
        self._evals = tqdm(total=evaluations, desc=f"{label} evaluations", unit="eval",
                           file=sys.stderr, position=1, dynamic_ncols=True)
        self._bars = [self._gens, self._evals]

    def evaluated(self):
        self._evals.update(1)

    def generation(self, n, unique, valid, front):
        self._gens.update(n - self._gens.n)
        # an ordered postfix: tqdm sorts keyword postfixes alphabetically
        self._gens.set_postfix(ordered_dict={"unique": unique, "valid": valid, "front": front})

    def close(self):
        for bar in self._bars:
            bar.close()
        self._bars = []


def make_progress(quiet: bool = False) -> Progress:
    """Bars when stderr is a terminal and not ``quiet``; otherwise silence."""
    if quiet or not sys.stderr.isatty():
        return Progress()
    return BarProgress()
