"""Progress on stderr: tqdm bars on a terminal; elsewhere (a batch job, a notebook's captured
stream, CI) one log line per generation, since bars redrawn in place make no sense in a file."""

from __future__ import annotations

import sys
import time
from datetime import timedelta


class Progress:
    """Receives a run's progress; this base class ignores it (quiet runs, tests)."""

    def start(
        self, label: str, generations: int | None = None, evaluations: int | None = None
    ) -> None:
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
        self._gens = tqdm(
            total=generations,
            desc=f"{label} generations",
            unit="gen",
            file=sys.stderr,
            position=0,
            dynamic_ncols=True,
        )
        self._evals = tqdm(
            total=evaluations,
            desc=f"{label} evaluations",
            unit="eval",
            file=sys.stderr,
            position=1,
            dynamic_ncols=True,
        )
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


class LogProgress(Progress):
    """One line on stderr per generation: its number (of the total when a termination sets
    it), unique, valid and front designs so far, this session's evaluations per second and
    the time left (from the generations or the unique evaluations still to go, whichever
    ends the run first; "unknown" when no termination counts them). A run without
    generations (an enumeration) gets a line at each tenth of its evaluations. The clock is
    ``time.monotonic`` unless ``clock`` is given (tests)."""

    def __init__(self, clock=time.monotonic):
        self._clock = clock
        self._label = ""

    def start(self, label, generations=None, evaluations=None):
        self._label, self._generations, self._evaluations = label, generations, evaluations
        self._t0 = self._clock()
        self._done = self._gens = 0
        self._logged_tenth = 0

    def evaluated(self):
        self._done += 1
        if self._gens == 0 and self._evaluations:
            tenth = 10 * self._done // self._evaluations
            if tenth > self._logged_tenth:
                self._logged_tenth = tenth
                left = (self._evaluations - self._done) / self._rate()
                self._write(
                    f"{self._done}/{self._evaluations} evaluations; "
                    f"{self._rate():.3g} evaluations/s; time left {_duration(left)}"
                )

    def _rate(self) -> float:
        return self._done / max(self._clock() - self._t0, 1e-9)

    def generation(self, n, unique, valid, front):
        self._gens += 1
        elapsed = max(self._clock() - self._t0, 1e-9)
        estimates = []
        if self._generations is not None:
            estimates.append(max(self._generations - n, 0) * elapsed / self._gens)
        if self._evaluations is not None and self._done:
            estimates.append(max(self._evaluations - unique, 0) / self._rate())
        left = _duration(min(estimates)) if estimates else "unknown"
        of = f"/{self._generations}" if self._generations is not None else ""
        self._write(
            f"generation {n}{of}: {unique} unique, {valid} valid, {front} front "
            f"designs; {self._done / elapsed:.3g} evaluations/s; time left {left}"
        )

    def _write(self, text: str) -> None:
        print(f"[{self._label}] {text}", file=sys.stderr, flush=True)


def _duration(seconds: float) -> str:
    """Seconds as ``H:MM:SS`` (rounded to the second)."""
    return str(timedelta(seconds=round(seconds)))


def make_progress(quiet: bool = False) -> Progress:
    """Bars when stderr is a terminal, log lines (:class:`LogProgress`) when it is not;
    silence when ``quiet``."""
    if quiet:
        return Progress()
    return BarProgress() if sys.stderr.isatty() else LogProgress()
