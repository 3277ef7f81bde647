"""A comparison over seeds: the configured algorithm and random search with the same budget of
unique evaluations, against the exhaustive enumeration as the reference, in one report.

:func:`run_comparison` reuses the config's enumeration (``<output>/enumeration``; evaluated
where it is missing), runs the algorithm on every seed, then random search with the budget the
algorithm used (:func:`comparison_budget`), and writes into the comparison directory (default
``<output>/comparison``) one run directory per method and seed (``<method>/seed-N``) and the
report: the comparison table (median and quartiles of each indicator), every run's final
indicators, the anytime curves against unique evaluations, the fronts, the enumeration's design
table, the design explorer and the pictures of the exact Pareto designs
(:mod:`analysis.design_sections`), the design gallery and, for at most :data:`MAX_MAP_DESIGNS`
designs, the similarity map (the paper's Fig. 23).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.comparison_tables import comparison_table, enumeration_reference, final_indicators
from analysis.design_sections import design_sections, units_of
from analysis.document import ReportFiles, Section, comparison_sections, write_document
from analysis.figures import similarity_map
from analysis.gallery import GalleryItem, design_gallery
from analysis.indicators import exact_front, key_strings
from analysis.run_report import as_enumerated, largest_deviation, write_run_report, write_tables
from analysis.similarity import distance_matrix
from analysis.tables import flag_fronts
from grammar_evo.config import AlgorithmConfig, ExperimentConfig, TerminationConfig
from grammar_evo.design.problem import DesignProblem
from grammar_evo.design.space import decode, parse_genome
from grammar_evo.errors import ConfigError
from grammar_evo.search.enumeration import EnumerationResult, run_enumeration
from grammar_evo.search.executors import Executor
from grammar_evo.search.progress import Progress
from grammar_evo.search.runner import SearchResult, open_executor, run_search
from grammar_evo.search.store import STORE_NAME, read_table
from grammar_evo.spec.build import problem_of

COMPARISON_DIR = "comparison"
DEFAULT_SEEDS = tuple(range(1, 11))
RANDOM = "random"
# pairwise distances grow as n²/2 and cost up to seconds each: no map for bigger spaces
MAX_MAP_DESIGNS = 60
# saved meshes (problems/data) whose designs a problem's similarity map marks, with the role
SAVED_INPUTS = {
    "pillow": (
        ("pillow_design_a", "input"),
        ("pillow_design_b", "input"),
        ("pillow_submesh", "submesh"),
    )
}
# a design with several roles is drawn as the first of them
ROLE_ORDER = ("supermesh", "input", "submesh", "pareto", "evaluation-invalid")


@dataclass(frozen=True)
class ComparisonResult:
    """The outcome of :func:`run_comparison`.

    Attributes
    ----------
    out_dir : Path
    report : ReportFiles
    table : DataFrame
        One row per method, the enumeration last: ``runs``, ``full_recall`` and the median
        and quartiles of each statistic (see :func:`analysis.comparison_tables.comparison_table`).
    budget : int
        The unique evaluations at which every run's final indicators are taken.
    seeds : tuple of int
    runs : dict
        (method, seed) → :class:`~grammar_evo.search.runner.SearchResult`.
    enumeration : EnumerationResult
    """

    out_dir: Path
    report: ReportFiles
    table: pd.DataFrame
    budget: int
    seeds: tuple[int, ...]
    runs: dict[tuple[str, int], SearchResult]
    enumeration: EnumerationResult


def comparison_seeds(
    config: ExperimentConfig, seeds: Sequence[int] | None = None
) -> tuple[int, ...]:
    """Return ``seeds``, else the config's seeds if it lists several, else
    :data:`DEFAULT_SEEDS`.

    Raises
    ------
    ConfigError
        If ``seeds`` is empty or has a repeated seed.
    """
    if seeds is None:
        return config.seeds if len(config.seeds) > 1 else DEFAULT_SEEDS
    seeds = tuple(int(s) for s in seeds)
    if not seeds or len(set(seeds)) != len(seeds):
        raise ConfigError(f"a comparison needs distinct seeds, got {list(seeds)}")
    return seeds


def comparison_budget(unique_evaluations: Sequence[int], limit: int | None = None) -> int:
    """Return the budget of unique evaluations for random search: the median (rounded up)
    of the algorithm's runs, at most ``limit`` (the config's ``unique_evaluations``: a search
    stops at the end of the generation that reaches it, past it by different amounts).

    Raises
    ------
    ValueError
        If there are no runs.
    """
    if len(unique_evaluations) == 0:
        raise ValueError("no runs to take a budget from")
    median = math.ceil(float(np.median(unique_evaluations)))
    return median if limit is None else min(median, limit)


def method_config(
    config: ExperimentConfig,
    method: str,
    out_dir: Path,
    seeds: tuple[int, ...],
    budget: int | None = None,
) -> ExperimentConfig:
    """The config of one method of a comparison: the config's algorithm and termination, or
    (``method`` "random" other than the config's) random search of the config's population
    size stopped at ``budget`` unique evaluations or the config's wall time; its seeds run in
    ``out_dir/<method>/seed-N``."""
    changes: dict = {}
    if method != config.algorithm.name:
        changes["algorithm"] = AlgorithmConfig(RANDOM, pop_size=config.algorithm.pop_size)
        changes["termination"] = TerminationConfig(
            unique_evaluations=budget, wall_time=config.termination.wall_time
        )
    return dataclasses.replace(
        config,
        name=f"{config.name}-{method}",
        seeds=seeds,
        output=out_dir / method,
        seed_dirs=True,
        **changes,
    )


def run_comparison(
    config: ExperimentConfig,
    seeds: Sequence[int] | None = None,
    out_dir: str | Path | None = None,
    executor: Executor | None = None,
    *,
    resume: bool = False,
    progress: Progress | None = None,
) -> ComparisonResult:
    """Run the enumeration, the config's algorithm on every seed and random search with the
    same budget, then write the comparison report.

    Parameters
    ----------
    config : ExperimentConfig
    seeds : sequence of int, optional
        Default: see :func:`comparison_seeds`.
    out_dir : path, optional
        Default: ``<output>/comparison``.
    executor : Executor, optional
        Default: the config's (created and closed here); the distances of the similarity map
        run on it too.
    resume : bool
        Continue (or reuse) the runs stored in ``out_dir`` instead of refusing to.
    progress : Progress, optional

    Raises
    ------
    ConfigError
        If the problem or a parameter is not allowed, ``out_dir`` holds a run and ``resume``
        is false, or a stored run cannot be resumed.
    """
    seeds = comparison_seeds(config, seeds)
    out = Path(out_dir) if out_dir is not None else config.output / COMPARISON_DIR
    methods = tuple(dict.fromkeys((config.algorithm.name, RANDOM)))
    if not resume:
        for method in methods:
            for seed in seeds:
                path = out / method / f"seed-{seed}" / STORE_NAME
                if path.exists():
                    raise ConfigError(
                        f"{path} already exists: pass --resume to continue "
                        "or reuse the runs, or choose another output directory"
                    )
    problem = problem_of(config.problem)
    own = executor is None
    if own:
        executor = open_executor(config)
    try:
        enumeration = run_enumeration(
            config, resume=True, executor=executor, progress=progress, problem=problem
        )
        write_tables(enumeration.run_dir)
        write_run_report(enumeration.run_dir)
        algorithm = method_config(config, methods[0], out, seeds)
        runs = {
            (methods[0], seed): run_search(
                algorithm,
                seed,
                resume=resume,
                executor=executor,
                progress=progress,
                problem=problem,
            )
            for seed in seeds
        }
        budget = comparison_budget(
            [r.unique_designs for r in runs.values()], config.termination.unique_evaluations
        )
        for method in methods[1:]:
            baseline = method_config(config, method, out, seeds, budget)
            runs.update(
                {
                    (method, seed): run_search(
                        baseline,
                        seed,
                        resume=resume,
                        executor=executor,
                        progress=progress,
                        problem=problem,
                    )
                    for seed in seeds
                }
            )
        files, table = _write_report(config, problem, enumeration, runs, budget, out, executor)
    finally:
        if own:
            executor.close()
    return ComparisonResult(out, files, table, budget, seeds, runs, enumeration)


def _write_report(config, problem, enumeration, runs, budget, out, executor):
    objectives = list(problem.objectives)
    designs = read_table(enumeration.run_dir, "designs")
    stored = {key: read_table(r.run_dir, "designs") for key, r in runs.items()}
    tables = {key: as_enumerated(t, designs, objectives) for key, t in stored.items()}
    sections = comparison_sections(
        designs, tables, objectives, out, budget=budget, units=units_of(problem)
    )
    deviation = largest_deviation(stored.values(), designs, objectives)
    sections.append(
        Section(
            "Runs",
            (
                "Every run's own end (the final indicators above are taken at the budget); "
                "`grammar-evo report <method directory>` writes a run's own report. The indicators "
                "take each design's objectives as the enumeration evaluated it: the runs' own "
                f"values differ from them by {deviation:.3g} at most (relative), as a design's "
                "metrics depend slightly on the genome that represents it.",
                runs_table(runs, out),
            ),
        )
    )
    flagged = flag_fronts(designs, objectives)
    shown = flagged if len(flagged) <= MAX_MAP_DESIGNS else flagged[flagged["pareto"]]
    meshes = {
        i: decode(problem.space, parse_genome(g)).mesh
        for i, g in zip(shown.index, shown["genome"], strict=True)
    }
    sections += design_sections(designs, objectives, problem, out)
    sections.append(_gallery(flagged, meshes, objectives, out))
    if len(flagged) <= MAX_MAP_DESIGNS:
        sections.append(
            _similarity(problem, flagged, [meshes[i] for i in flagged.index], out, executor)
        )
    files = write_document(out, f"Comparison on problem {problem.name}: {config.name}", sections)
    keys, F = exact_front(designs, objectives)
    table = comparison_table(
        final_indicators(tables, objectives, keys, F, budget=budget), enumeration_reference(designs)
    )
    return files, table


def runs_table(runs: dict[tuple[str, int], SearchResult], out_dir: Path) -> pd.DataFrame:
    """One row per run: method, seed, status, stop reason, generations, unique and valid
    designs, front size and run directory (relative to ``out_dir``)."""
    return pd.DataFrame(
        [
            {
                "method": method,
                "seed": seed,
                "status": r.status,
                "stop_reason": r.stop_reason,
                "generations": r.generations,
                "unique_designs": r.unique_designs,
                "valid_designs": r.valid_designs,
                "front": len(r.front),
                "run_dir": Path(os.path.relpath(r.run_dir, out_dir)).as_posix(),
            }
            for (method, seed), r in runs.items()
        ]
    )


def _gallery(flagged: pd.DataFrame, meshes: dict, objectives: list[str], out: Path) -> Section:
    rows = flagged.loc[[i for i in meshes if flagged.at[i, "valid"]]]
    items = [
        GalleryItem(
            f"{i + 1}: {row['design'][:6]}",
            meshes[i],
            {m: row[f"{m}_norm"] for m in objectives},
            pareto=bool(row["pareto"]),
        )
        for i, row in rows.iterrows()
    ]
    which = (
        "every valid design"
        if len(meshes) == len(flagged)
        else f"the Pareto designs (of {len(flagged)} designs)"
    )
    text = (
        f"The coarse meshes of {which}, numbered as in the similarity map, with their "
        "metrics normalised by the maximum (0 to 1, lower is better); boundary in red, "
        "singularities in pink, Pareto designs in bold."
    )
    return Section("Design gallery", (text, *design_gallery(items, objectives, out / "gallery")))


def design_roles(problem: DesignProblem, flagged: pd.DataFrame) -> dict[int, str]:
    """Return the row position → role of the designs of an enumeration's flagged design table
    that a similarity map marks: the supermesh (every gene on), the designs of the
    problem's :data:`SAVED_INPUTS` (density reduced, as decoding does), the exact Pareto
    designs and the evaluation-invalid ones; a design with several roles gets the first
    of :data:`ROLE_ORDER`."""
    from grammar_evo.design.space import design_key
    from problems.catalog import saved_mesh

    named = {decode(problem.space, (True,) * problem.space.n_genes).key.hex(): ["supermesh"]}
    for name, role in SAVED_INPUTS.get(problem.name, ()):
        named.setdefault(design_key(problem.space, saved_mesh(name)).hex(), []).append(role)
    roles = {}
    for i, (key, valid, pareto) in enumerate(
        zip(key_strings(flagged["key"]), flagged["valid"], flagged["pareto"], strict=True)
    ):
        found = [
            *named.get(key, []),
            *(["pareto"] if pareto else []),
            *([] if valid else ["evaluation-invalid"]),
        ]
        if found:
            roles[i] = min(found, key=ROLE_ORDER.index)
    return roles


def _similarity(
    problem: DesignProblem, flagged: pd.DataFrame, meshes: list, out: Path, executor: Executor
) -> Section:
    result = distance_matrix(meshes, executor=executor)
    roles = design_roles(problem, flagged)
    labels = [str(i + 1) for i in range(len(meshes))]
    figure = similarity_map(result.matrix, labels, roles, out / "similarity_map")
    distances = out / "distances.csv"
    pd.DataFrame(
        result.matrix, index=flagged["design"].to_numpy(), columns=flagged["design"].to_numpy()
    ).rename_axis("design").to_csv(distances)
    supermesh = next(i for i, r in roles.items() if r == "supermesh")
    table = pd.DataFrame(
        {
            "label": labels,
            "design": flagged["design"].to_numpy(),
            "role": [roles.get(i, "") for i in range(len(meshes))],
            "distance_to_supermesh": result.matrix[supermesh],
        }
    )
    text = (
        f"The {len(meshes)} designs placed by classical MDS of their topological "
        "distances (the fewest strip deletions and additions from one to the other; "
        f"{result.computed} pairs computed, all in `{distances.name}`); a grey line joins "
        "the designs at the smallest distance. Marked: the supermesh (every gene on)"
        + (", the designs of the saved inputs and submesh" if problem.name in SAVED_INPUTS else "")
        + ", the exact Pareto designs and the evaluation-invalid designs."
    )
    return Section("Similarity map", (text, *figure, distances, table))
