"""Experiment configs: TOML files that say what to search, how, for how long and where to store.

A config is validated on load; every error is a :class:`~grammar_evo.errors.ConfigError`
naming the key (``[section] key``) and the allowed values. Relative ``output`` paths are read
from the config file's directory, so a run does not depend on the working directory.

Schema (every key but ``[problem] name`` and one termination criterion is optional)::

    name = "gridshell"                 # default: the file's stem
    seed = 1                           # or seeds = [1, 2, 3] (one run directory per seed)
    output = "out/gridshell"           # default: "out/<name>"

    [problem]
    name = "gridshell"
    params = {}                        # keyword arguments of the problem's builder

    [algorithm]
    name = "nsga2"                     # nsga2 | nsga3 | smsemoa | moead | surrogate | random
    pop_size = 20
    n_offsprings = 20                  # nsga2, nsga3, smsemoa (default pop_size)
    duplicates = "key"                 # key | genome | none
    reject_evaluated = true            # with "key": also reject designs evaluated in the run
    ref_partitions = 4                 # nsga3, moead: Das-Dennis reference directions
    n_neighbors = 10                   # moead
    prob_neighbor_mating = 0.9         # moead
    pool = 20                          # surrogate: candidates screened per evaluated design
    n_initial = 80                     # surrogate: random designs first (default 4 x pop_size)

    [operators]
    sampling = "binary_random"
    crossover = "uniform"              # uniform | two_point | hux
    crossover_prob = 0.9
    mutation = "bitflip"
    mutation_prob = 0.1                # per-gene flip probability (default 1 / genes)

    [termination]                      # the run stops at the first criterion reached
    generations = 30
    unique_evaluations = 200
    wall_time = 100                    # seconds, or "90s", "5m", "1h"

    [executor]
    kind = "process"                   # serial | process | dask
    workers = 2                        # process (default: cores)
    scheduler = "tcp://host:8786"      # dask (or pass --scheduler on the command line)
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from grammar_evo.errors import ConfigError

ALGORITHMS = ("nsga2", "nsga3", "smsemoa", "moead", "surrogate", "random")
CROSSOVERS = ("uniform", "two_point", "hux")
MUTATIONS = ("bitflip",)
SAMPLINGS = ("binary_random",)
DUPLICATES = ("key", "genome", "none")
EXECUTORS = ("serial", "process", "dask")
# algorithm keys that only some algorithms read: a key given to another is a mistake
_ONLY_FOR = {
    "n_offsprings": ("nsga2", "nsga3", "smsemoa"),
    "ref_partitions": ("nsga3", "moead"),
    "n_neighbors": ("moead",),
    "prob_neighbor_mating": ("moead",),
    "pool": ("surrogate",),
    "n_initial": ("surrogate",),
}


@dataclass(frozen=True)
class ProblemConfig:
    name: str
    params: dict = field(default_factory=dict)


@dataclass(frozen=True)
class AlgorithmConfig:
    name: str = "nsga2"
    pop_size: int = 20
    n_offsprings: int | None = None
    duplicates: str = "key"
    reject_evaluated: bool = True
    ref_partitions: int | None = None
    n_neighbors: int = 10
    prob_neighbor_mating: float = 0.9
    pool: int = 20
    n_initial: int | None = None


@dataclass(frozen=True)
class OperatorsConfig:
    sampling: str = "binary_random"
    crossover: str = "uniform"
    crossover_prob: float = 0.9
    mutation: str = "bitflip"
    mutation_prob: float | None = None


@dataclass(frozen=True)
class TerminationConfig:
    generations: int | None = None
    unique_evaluations: int | None = None
    wall_time: float | None = None


@dataclass(frozen=True)
class ExecutorConfig:
    kind: str = "process"
    workers: int | None = None
    scheduler: str | None = None


@dataclass(frozen=True)
class ExperimentConfig:
    """A validated experiment; ``output`` is absolute, ``source`` is the file read (or None).

    ``seed_dirs`` says whether each seed runs in ``output/seed-N`` (default: when there are
    several seeds), so that picking one seed of a multi-seed config keeps its directory.
    """

    name: str
    problem: ProblemConfig
    algorithm: AlgorithmConfig = AlgorithmConfig()
    operators: OperatorsConfig = OperatorsConfig()
    termination: TerminationConfig = TerminationConfig(generations=20)
    seeds: tuple[int, ...] = (1,)
    executor: ExecutorConfig = ExecutorConfig()
    output: Path = Path("out")
    source: Path | None = None
    seed_dirs: bool | None = None

    def search_dict(self) -> dict[str, Any]:
        """The parts that decide a run's results (not where or on what it runs), as plain data."""
        return {"name": self.name, "problem": asdict(self.problem),
                "algorithm": asdict(self.algorithm), "operators": asdict(self.operators),
                "termination": asdict(self.termination)}

    def run_dir(self, seed: int) -> Path:
        """The run directory of ``seed``: ``output`` for a single seed, else ``output/seed-N``."""
        per_seed = len(self.seeds) > 1 if self.seed_dirs is None else self.seed_dirs
        return self.output / f"seed-{seed}" if per_seed else self.output


def load_config(path: str | Path) -> ExperimentConfig:
    """Read and validate a TOML experiment config.

    Raises
    ------
    ConfigError
        If the file is not TOML or a key is unknown, missing or not allowed.
    FileNotFoundError
        If there is no such file.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{path}: not valid TOML: {err}") from err
    try:
        return parse_config(data, base=path.resolve().parent, default_name=path.stem,
                            source=path)
    except ConfigError as err:
        raise ConfigError(f"{path}: {err}") from err


def parse_config(data: dict, base: Path | None = None, default_name: str = "run",
                 source: Path | None = None) -> ExperimentConfig:
    """Validate a config given as a dict (a parsed TOML document); see :func:`load_config`."""
    _keys("top level", data, {"name", "seed", "seeds", "output", "problem", "algorithm",
                              "operators", "termination", "executor"})
    name = _get(data, "top level", "name", str, default_name)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise ConfigError(f"name must be letters, digits, '_', '-' or '.', got {name!r}")
    if "problem" not in data:
        raise ConfigError("[problem] section is missing (it needs at least a name)")
    output = Path(_get(data, "top level", "output", str, f"out/{name}"))
    if not output.is_absolute():
        output = (base or Path.cwd()) / output
    return ExperimentConfig(
        name=name,
        problem=_problem(_section(data, "problem")),
        algorithm=_algorithm(_section(data, "algorithm")),
        operators=_operators(_section(data, "operators")),
        termination=_termination(_section(data, "termination")),
        seeds=_seeds(data),
        executor=_executor(_section(data, "executor")),
        output=output,
        source=source,
    )


def _section(data: dict, name: str) -> dict:
    section = data.get(name, {})
    if not isinstance(section, dict):
        raise ConfigError(f"[{name}] must be a table, got {section!r}")
    return section


def _keys(where: str, section: dict, allowed: set[str]) -> None:
    unknown = sorted(set(section) - allowed)
    if unknown:
        raise ConfigError(f"{where}: unknown key {unknown[0]!r}; allowed keys: "
                          f"{', '.join(sorted(allowed))}")


def _get(section: dict, where: str, key: str, kind: type | tuple, default: Any) -> Any:
    if key not in section:
        return default
    value = section[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    # bool is an int in Python, but `pop_size = true` is a mistake, not 1
    if isinstance(value, bool) and bool not in kinds or not isinstance(value, kinds):
        names = " or ".join(k.__name__ for k in kinds)
        raise ConfigError(f"{where} {key} must be {names}, got {value!r}")
    return value


def _choice(section: dict, where: str, key: str, allowed: tuple[str, ...], default: str) -> str:
    value = _get(section, where, key, str, default)
    if value not in allowed:
        raise ConfigError(f"{where} {key} must be one of {', '.join(allowed)}, got {value!r}")
    return value


def _int(section: dict, where: str, key: str, default: int | None, least: int) -> int | None:
    value = _get(section, where, key, int, default)
    if value is not None and value < least:
        raise ConfigError(f"{where} {key} must be an integer >= {least}, got {value}")
    return value


def _probability(section: dict, where: str, key: str, default: float | None) -> float | None:
    value = _get(section, where, key, (int, float), default)
    if value is not None and not 0 <= value <= 1:
        raise ConfigError(f"{where} {key} must be a probability in [0, 1], got {value}")
    return None if value is None else float(value)


def _problem(s: dict) -> ProblemConfig:
    _keys("[problem]", s, {"name", "params"})
    if "name" not in s:
        raise ConfigError("[problem] name is missing (a problem name, e.g. 'gridshell')")
    return ProblemConfig(_get(s, "[problem]", "name", str, None),
                         dict(_get(s, "[problem]", "params", dict, {})))


def _algorithm(s: dict) -> AlgorithmConfig:
    w = "[algorithm]"
    _keys(w, s, {f for f in AlgorithmConfig.__dataclass_fields__})
    name = _choice(s, w, "name", ALGORITHMS, "nsga2")
    for key, users in _ONLY_FOR.items():
        if key in s and name not in users:
            raise ConfigError(f"{w} {key} applies only to {', '.join(users)}, not {name}")
    if name == "moead" and "pop_size" in s:
        raise ConfigError(f"{w} pop_size does not apply to moead: its population is one per "
                          "reference direction (set ref_partitions)")
    duplicates = _choice(s, w, "duplicates", DUPLICATES, "key")
    if name == "moead" and "duplicates" in s and duplicates != "none":
        raise ConfigError(f"{w} duplicates must be 'none' for moead (pymoo's MOEA/D replaces "
                          f"neighbours one offspring each), got {duplicates!r}")
    reject = _get(s, w, "reject_evaluated", bool, True)
    if "reject_evaluated" in s and reject and duplicates != "key":
        raise ConfigError(f"{w} reject_evaluated needs duplicates = 'key', got {duplicates!r}")
    return AlgorithmConfig(
        name=name,
        pop_size=_int(s, w, "pop_size", 20, 2),
        n_offsprings=_int(s, w, "n_offsprings", None, 1),
        duplicates="none" if name == "moead" else duplicates,
        reject_evaluated=reject and duplicates == "key" and name != "moead",
        ref_partitions=_int(s, w, "ref_partitions", None, 1),
        n_neighbors=_int(s, w, "n_neighbors", 10, 2),
        prob_neighbor_mating=_probability(s, w, "prob_neighbor_mating", 0.9),
        pool=_int(s, w, "pool", 20, 1),
        n_initial=_int(s, w, "n_initial", None, 2),
    )


def _operators(s: dict) -> OperatorsConfig:
    w = "[operators]"
    _keys(w, s, {f for f in OperatorsConfig.__dataclass_fields__})
    return OperatorsConfig(
        sampling=_choice(s, w, "sampling", SAMPLINGS, "binary_random"),
        crossover=_choice(s, w, "crossover", CROSSOVERS, "uniform"),
        crossover_prob=_probability(s, w, "crossover_prob", 0.9),
        mutation=_choice(s, w, "mutation", MUTATIONS, "bitflip"),
        mutation_prob=_probability(s, w, "mutation_prob", None),
    )


def _termination(s: dict) -> TerminationConfig:
    w = "[termination]"
    _keys(w, s, {f for f in TerminationConfig.__dataclass_fields__})
    if not s:
        raise ConfigError(f"{w} needs at least one of generations, unique_evaluations, "
                          "wall_time")
    wall = _get(s, w, "wall_time", (int, float, str), None)
    return TerminationConfig(
        generations=_int(s, w, "generations", None, 1),
        unique_evaluations=_int(s, w, "unique_evaluations", None, 1),
        wall_time=None if wall is None else parse_duration(wall, f"{w} wall_time"),
    )


def parse_duration(value: int | float | str, where: str = "duration") -> float:
    """Return seconds from a number of seconds or a string like ``"90s"``, ``"5m"``, ``"1h"``.

    Raises
    ------
    ConfigError
        If the value is not a positive duration.
    """
    units = {"s": 1.0, "m": 60.0, "h": 3600.0}
    if isinstance(value, str):
        match = re.fullmatch(r"\s*(\d+(?:\.\d*)?)\s*([smh]?)\s*", value)
        if not match:
            raise ConfigError(f"{where} must be seconds or a string like '90s', '5m', '1h', "
                              f"got {value!r}")
        value = float(match[1]) * units[match[2] or "s"]
    if value <= 0:
        raise ConfigError(f"{where} must be positive, got {value}")
    return float(value)


def _seeds(data: dict) -> tuple[int, ...]:
    if "seed" in data and "seeds" in data:
        raise ConfigError("give either seed or seeds, not both")
    if "seeds" in data:
        seeds = data["seeds"]
        if (not isinstance(seeds, list) or not seeds
                or not all(isinstance(x, int) and not isinstance(x, bool) for x in seeds)):
            raise ConfigError(f"seeds must be a non-empty list of integers, got {seeds!r}")
        if len(set(seeds)) != len(seeds):
            raise ConfigError(f"seeds must be distinct, got {seeds}")
        return tuple(seeds)
    return (_get(data, "top level", "seed", int, 1),)


def _executor(s: dict) -> ExecutorConfig:
    w = "[executor]"
    _keys(w, s, {f for f in ExecutorConfig.__dataclass_fields__})
    kind = _choice(s, w, "kind", EXECUTORS, "process")
    workers = _int(s, w, "workers", None, 1)
    scheduler = _get(s, w, "scheduler", str, None)
    if workers is not None and kind != "process":
        raise ConfigError(f"{w} workers applies only to kind = 'process', not {kind!r}")
    if scheduler is not None and kind != "dask":
        raise ConfigError(f"{w} scheduler applies only to kind = 'dask', not {kind!r}")
    return ExecutorConfig(kind, workers, scheduler)
