"""Experiment configs: TOML files that say what to search, how, for how long and where to store.

A config is validated on load; every error is a :class:`~grammar_evo.errors.ConfigError`
naming the key (``[section] key``) and the allowed values: numbers are finite and in range,
seeds in [0, 2^63 - 1], and sizes whose run cannot fit in memory are refused with the
estimate (:mod:`grammar_evo.memory`). Relative ``output`` paths are read
from the config file's directory, so a run does not depend on the working directory.

Schema (every key but ``[problem] name`` and one termination criterion is optional)::

    name = "gridshell"                 # default: the file's stem
    seed = 1                           # or seeds = [1, 2, 3] (one run directory per seed)
    output = "out/gridshell"           # default: "out/<name>"

    [problem]
    name = "gridshell"
    params = {}                        # keyword arguments of the problem's builder
    # or a problem defined by data: inputs = [...] or supermesh = "...", evaluator, boundary...
    # (every key in grammar_evo/spec/schema.py)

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
    screen = true                      # nsga2, nsga3, smsemoa: surrogate screening wrapper
    neighbours = true                  # screen: the front's one-gene neighbours join the pool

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
    timeout = 10                       # dask: seconds to wait for the scheduler to answer
    worker_timeout = 60                # dask: seconds the run waits with no worker at all
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from grammar_evo.checks import check_keys, choice_value, typed_value
from grammar_evo.errors import ConfigError
from grammar_evo.memory import check_memory
from grammar_evo.spec.schema import ProblemSpec, is_spec, parse_problem_spec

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
    "screen": ("nsga2", "nsga3", "smsemoa"),
}
# keys of the screening wrapper (grammar_evo.search.screening), also read with screen = true
_SCREEN_KEYS = ("pool", "n_initial", "neighbours")
# seeds are stored in SQLite INTEGER columns and must be valid numpy generator seeds
MAX_SEED = 2**63 - 1


@dataclass(frozen=True)
class ProblemConfig:
    """A registered problem (``name`` and its builder's ``params``), or a problem defined by
    data (``spec``, see :mod:`grammar_evo.spec.schema`)."""

    name: str
    params: dict = field(default_factory=dict)
    spec: ProblemSpec | None = None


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
    screen: bool = False
    neighbours: bool = True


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
    timeout: float = 10.0
    worker_timeout: float = 60.0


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
        """The parts that decide a run's results (not where or on what it runs), as plain data
        (JSON types: a stored run's config compares equal to it)."""
        problem = asdict(self.problem)
        if problem["spec"] is None:
            del problem["spec"]  # a registered problem is stored as it was before specs
        algorithm = asdict(self.algorithm)
        if not algorithm["screen"]:  # stored as it was before the screening keys
            del algorithm["screen"], algorithm["neighbours"]
        return json.loads(
            json.dumps(
                {
                    "name": self.name,
                    "problem": problem,
                    "algorithm": algorithm,
                    "operators": asdict(self.operators),
                    "termination": asdict(self.termination),
                }
            )
        )

    def run_dir(self, seed: int) -> Path:
        """The run directory of ``seed``: ``output`` for a single seed, else ``output/seed-N``."""
        per_seed = len(self.seeds) > 1 if self.seed_dirs is None else self.seed_dirs
        return self.output / f"seed-{seed}" if per_seed else self.output


def load_config(path: str | Path) -> ExperimentConfig:
    """Read and validate a TOML experiment config.

    Raises
    ------
    ConfigError
        If the file is not UTF-8 TOML, a key is unknown, missing or out of range, or the
        run cannot fit in this machine's memory (see :func:`check_memory`).
    FileNotFoundError
        If there is no such file.

    Examples
    --------
    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / "toy.toml"
    >>> _ = path.write_text('[problem]\\nname = "toy"\\n[termination]\\ngenerations = 3\\n')
    >>> config = ge.load_config(path)
    >>> config.name, config.output == path.parent / "out" / "toy"
    ('toy', True)
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as err:
        raise ConfigError(
            f"{path}: not UTF-8 text (byte {err.object[err.start]:#04x} at offset {err.start})"
        ) from err
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{path}: not valid TOML: {err}") from err
    try:
        return parse_config(data, base=path.resolve().parent, default_name=path.stem, source=path)
    except ConfigError as err:
        raise ConfigError(f"{path}: {err}") from err


def parse_config(
    data: dict, base: Path | None = None, default_name: str = "run", source: Path | None = None
) -> ExperimentConfig:
    """Validate a config given as a dict (a parsed TOML document); see :func:`load_config`.

    The memory check assumes the smallest problem (one gene); :func:`check_memory` repeats it
    once the problem's genes are known.

    Examples
    --------
    >>> config = ge.parse_config({"problem": {"name": "toy"}, "termination": {"generations": 3}})
    >>> config.name, config.problem.name, config.termination.generations, config.seeds
    ('run', 'toy', 3, (1,))
    """
    check_keys(
        "top level",
        data,
        {
            "name",
            "seed",
            "seeds",
            "output",
            "problem",
            "algorithm",
            "operators",
            "termination",
            "executor",
        },
    )
    name = typed_value(data, "top level", "name", str, default_name)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise ConfigError(f"name must be letters, digits, '_', '-' or '.', got {name!r}")
    if "problem" not in data:
        raise ConfigError("[problem] section is missing (it needs at least a name)")
    output = typed_value(data, "top level", "output", str, f"out/{name}")
    if not output.strip() or "\0" in output:
        raise ConfigError(f"top level output must be a directory path, got {output!r}")
    output = Path(output)
    if not output.is_absolute():
        output = (base or Path.cwd()) / output
    config = ExperimentConfig(
        name=name,
        problem=_problem(_section(data, "problem"), base),
        algorithm=_algorithm(_section(data, "algorithm")),
        operators=_operators(_section(data, "operators")),
        termination=_termination(_section(data, "termination")),
        seeds=_seeds(data),
        executor=_executor(_section(data, "executor")),
        output=output,
        source=source,
    )
    check_memory(config)
    return config


def _section(data: dict, name: str) -> dict:
    section = data.get(name, {})
    if not isinstance(section, dict):
        raise ConfigError(f"[{name}] must be a table, got {section!r}")
    return section


def _int(section: dict, where: str, key: str, default: int | None, least: int) -> int | None:
    # no upper bound here: sizes are bounded by check_memory, counts of generations or
    # evaluations only stop a run
    value = typed_value(section, where, key, int, default)
    if value is not None and value < least:
        raise ConfigError(f"{where} {key} must be an integer >= {least}, got {value}")
    return value


def _probability(section: dict, where: str, key: str, default: float | None) -> float | None:
    value = typed_value(section, where, key, (int, float), default)
    # NaN compares false with everything, so it fails this test too
    if value is not None and not 0 <= value <= 1:
        raise ConfigError(f"{where} {key} must be a probability in [0, 1], got {value}")
    return None if value is None else float(value)


def _problem(s: dict, base: Path | None = None) -> ProblemConfig:
    if is_spec(s):
        if "params" in s:
            raise ConfigError(
                "[problem] params applies only to a registered problem; a "
                "problem defined by inputs or supermesh takes its settings as keys"
            )
        _finite_params(s, "[problem]")
        spec = parse_problem_spec(s, base)
        return ProblemConfig(spec.name, {}, spec)
    check_keys("[problem]", s, {"name", "params"})
    if "name" not in s:
        raise ConfigError("[problem] name is missing (a problem name, e.g. 'gridshell')")
    params = dict(typed_value(s, "[problem]", "params", dict, {}))
    _finite_params(params, "[problem] params")
    return ProblemConfig(typed_value(s, "[problem]", "name", str, None), params)


def _finite_params(value: Any, where: str) -> None:
    """Refuse NaN and infinities anywhere in the problem's parameters: no builder means them."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{where} must be a finite number, got {value}")
    if isinstance(value, dict):
        for key, item in value.items():
            _finite_params(item, f"{where}.{key}")
    elif isinstance(value, list):
        for i, item in enumerate(value):
            _finite_params(item, f"{where}[{i}]")


def _algorithm(s: dict) -> AlgorithmConfig:
    w = "[algorithm]"
    check_keys(w, s, {f for f in AlgorithmConfig.__dataclass_fields__})
    name = choice_value(s, w, "name", ALGORITHMS, "nsga2")
    screen = typed_value(s, w, "screen", bool, False)
    for key, users in _ONLY_FOR.items():
        if key in s and name not in users and not (screen and key in _SCREEN_KEYS):
            raise ConfigError(f"{w} {key} applies only to {', '.join(users)}, not {name}")
    if name == "moead" and "pop_size" in s:
        raise ConfigError(
            f"{w} pop_size does not apply to moead: its population is one per "
            "reference direction (set ref_partitions)"
        )
    duplicates = choice_value(s, w, "duplicates", DUPLICATES, "key")
    if name == "moead" and "duplicates" in s and duplicates != "none":
        raise ConfigError(
            f"{w} duplicates must be 'none' for moead (pymoo's MOEA/D replaces "
            f"neighbours one offspring each), got {duplicates!r}"
        )
    reject = typed_value(s, w, "reject_evaluated", bool, True)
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
        screen=screen,
        neighbours=_screen_flag(s, w, screen),
    )


def _screen_flag(s: dict, w: str, screen: bool) -> bool:
    if "neighbours" in s and not screen:
        raise ConfigError(f"{w} neighbours applies only with screen = true")
    return typed_value(s, w, "neighbours", bool, True)


def _operators(s: dict) -> OperatorsConfig:
    w = "[operators]"
    check_keys(w, s, {f for f in OperatorsConfig.__dataclass_fields__})
    return OperatorsConfig(
        sampling=choice_value(s, w, "sampling", SAMPLINGS, "binary_random"),
        crossover=choice_value(s, w, "crossover", CROSSOVERS, "uniform"),
        crossover_prob=_probability(s, w, "crossover_prob", 0.9),
        mutation=choice_value(s, w, "mutation", MUTATIONS, "bitflip"),
        mutation_prob=_probability(s, w, "mutation_prob", None),
    )


def _termination(s: dict) -> TerminationConfig:
    w = "[termination]"
    check_keys(w, s, {f for f in TerminationConfig.__dataclass_fields__})
    if not s:
        raise ConfigError(f"{w} needs at least one of generations, unique_evaluations, wall_time")
    wall = typed_value(s, w, "wall_time", (int, float, str), None)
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
            raise ConfigError(
                f"{where} must be seconds or a string like '90s', '5m', '1h', got {value!r}"
            )
        value = float(match[1]) * units[match[2] or "s"]
    try:
        seconds = float(value)
    except OverflowError:
        seconds = math.inf
    # NaN would never stop a run, an infinity is no limit: leave the key out for that
    if not math.isfinite(seconds) or seconds <= 0:
        raise ConfigError(f"{where} must be a positive, finite number of seconds, got {value}")
    return seconds


def _seeds(data: dict) -> tuple[int, ...]:
    if "seed" in data and "seeds" in data:
        raise ConfigError("give either seed or seeds, not both")
    if "seeds" in data:
        seeds = data["seeds"]
        if (
            not isinstance(seeds, list)
            or not seeds
            or not all(isinstance(x, int) and not isinstance(x, bool) for x in seeds)
        ):
            raise ConfigError(f"seeds must be a non-empty list of integers, got {seeds!r}")
        for seed in seeds:
            check_seed(seed, "top level seeds")
        if len(set(seeds)) != len(seeds):
            raise ConfigError(f"seeds must be distinct, got {seeds}")
        return tuple(seeds)
    return (check_seed(typed_value(data, "top level", "seed", int, 1), "top level seed"),)


def check_seed(seed: int, where: str = "seed") -> int:
    """Return ``seed`` if it is an integer in [0, 2^63 - 1] (what the store and numpy take).

    Raises
    ------
    ConfigError
        Naming ``where``, if it is not.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ConfigError(f"{where} must be an integer in [0, 2^63 - 1], got {seed!r}")
    return seed


def check_workers(workers: int | None, where: str = "[executor] workers") -> int | None:
    """Return ``workers`` if it is None (one per core) or a positive integer.

    Raises
    ------
    ConfigError
        Naming ``where``, if it is not: 0 would silently mean every core.
    """
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise ConfigError(
            f"{where} must be an integer >= 1 (leave it out for one per core), got {workers!r}"
        )
    return workers


def _executor(s: dict) -> ExecutorConfig:
    w = "[executor]"
    check_keys(w, s, {f for f in ExecutorConfig.__dataclass_fields__})
    kind = choice_value(s, w, "kind", EXECUTORS, "process")
    workers = check_workers(typed_value(s, w, "workers", int, None), f"{w} workers")
    scheduler = typed_value(s, w, "scheduler", str, None)
    if scheduler is not None and not scheduler.strip():
        raise ConfigError(f"{w} scheduler must be an address like 'tcp://host:8786', got ''")
    if workers is not None and kind != "process":
        raise ConfigError(f"{w} workers applies only to kind = 'process', not {kind!r}")
    if scheduler is not None and kind != "dask":
        raise ConfigError(f"{w} scheduler applies only to kind = 'dask', not {kind!r}")
    timeouts = {}
    for key in ("timeout", "worker_timeout"):
        if key in s:
            if kind != "dask":
                raise ConfigError(f"{w} {key} applies only to kind = 'dask', not {kind!r}")
            timeouts[key] = parse_duration(
                typed_value(s, w, key, (int, float, str), None), f"{w} {key}"
            )
    return ExecutorConfig(kind, workers, scheduler, **timeouts)
