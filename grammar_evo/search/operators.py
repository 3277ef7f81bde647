"""Binary operators, set explicitly: pymoo's defaults are for real variables (and would
silently turn genomes into floats)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from pymoo.operators.crossover.hux import HalfUniformCrossover
from pymoo.operators.crossover.pntx import TwoPointCrossover
from pymoo.operators.crossover.ux import UniformCrossover
from pymoo.operators.mutation.bitflip import BitflipMutation
from pymoo.operators.sampling.rnd import BinaryRandomSampling

from grammar_evo.config import CROSSOVERS, OperatorsConfig
from grammar_evo.errors import ConfigError

_CROSSOVERS = {
    "uniform": UniformCrossover,
    "two_point": TwoPointCrossover,
    "hux": HalfUniformCrossover,
}


@dataclass(frozen=True)
class Operators:
    sampling: Any
    crossover: Any
    mutation: Any


def make_operators(config: OperatorsConfig, n_genes: int) -> Operators:
    """Return the sampling, crossover and mutation of ``config`` for genomes of ``n_genes``.

    The bit-flip mutation mutates every offspring, flipping each gene with probability
    ``config.mutation_prob`` (default ``1 / n_genes``: one flip per genome on average).

    Raises
    ------
    ConfigError
        If an operator name is unknown, or two-point crossover meets fewer than 3 genes.
    """
    if config.sampling != "binary_random":
        raise ConfigError(f"[operators] sampling must be binary_random, got {config.sampling!r}")
    if config.crossover not in _CROSSOVERS:
        raise ConfigError(
            f"[operators] crossover must be one of {', '.join(CROSSOVERS)}, "
            f"got {config.crossover!r}"
        )
    if config.mutation != "bitflip":
        raise ConfigError(f"[operators] mutation must be bitflip, got {config.mutation!r}")
    if config.crossover == "two_point" and n_genes < 3:
        raise ConfigError(
            f"[operators] crossover two_point needs at least 3 genes, the design "
            f"space has {n_genes}"
        )
    prob_var = config.mutation_prob if config.mutation_prob is not None else 1.0 / n_genes
    return Operators(
        sampling=BinaryRandomSampling(),
        crossover=_CROSSOVERS[config.crossover](prob=config.crossover_prob),
        mutation=BitflipMutation(prob=1.0, prob_var=prob_var),
    )
