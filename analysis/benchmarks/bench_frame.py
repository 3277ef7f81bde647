"""Timing of the frame solver on a synthetic pillow-like gridshell.

A 24 × 24-node doubly curved grid (576 nodes, 1104 rigid-jointed bars, 3444 free DOFs) spans
30 m × 30 m with a 6 m rise, is pinned at its four corners and carries the paper's two load
cases: 2 kN/m² lumped to plan tributary areas, and a 100 kN point load off the centre. Prints
medians of the process CPU time (``time.process_time``: on a shared machine the wall time
mostly measures the other processes) over the repeats and the ratio to the frame's share
(25 ms) of the 40 ms evaluation budget.

Run with ``python -m analysis.benchmarks.bench_frame [--repeats 20]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time
from collections.abc import Callable

import numpy as np
import scipy.sparse.linalg as spla

from analysis.benchmarks.common import tune_process
from grammar_evo.linalg import unheld_part
from grammar_evo.mechanics import (
    CHS_114_3X4,
    CHS_457_2X6_3,
    FrameModel,
    analyse,
    assemble,
    factorise,
    point_load,
    support_mask,
    surface_load,
)

FRAME_BUDGET_S = 25e-3
N_GRID = 24


def gridshell(span: float = 10.0, rise: float = 2.0) -> tuple[FrameModel, np.ndarray]:
    """The benchmark model and its loads, shape (2, n, 6)."""
    s = np.linspace(0.0, span, N_GRID)
    x, y = np.meshgrid(s, s, indexing="ij")
    z = rise * (1 - (2 * x / span - 1) ** 2) * (1 - (2 * y / span - 1) ** 2)
    nodes = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    ids = np.arange(N_GRID * N_GRID).reshape(N_GRID, N_GRID)
    elements = np.vstack(
        [
            np.column_stack([ids[:-1, :].ravel(), ids[1:, :].ravel()]),
            np.column_stack([ids[:, :-1].ravel(), ids[:, 1:].ravel()]),
        ]
    )
    on_edge = np.zeros((N_GRID, N_GRID), dtype=bool)
    on_edge[[0, -1], :] = on_edge[:, [0, -1]] = True
    on_edge = on_edge.ravel()
    boundary_bar = on_edge[elements[:, 0]] & on_edge[elements[:, 1]]
    corners = [ids[0, 0], ids[0, -1], ids[-1, 0], ids[-1, -1]]
    model = FrameModel.from_sections(
        nodes,
        elements,
        support_mask(len(nodes), pinned=corners),
        [CHS_114_3X4, CHS_457_2X6_3],
        boundary_bar.astype(np.int64),
    )
    h = span / (N_GRID - 1)
    weight = np.ones(N_GRID)
    weight[[0, -1]] = 0.5
    areas = (h * h * np.outer(weight, weight)).ravel()
    loads = np.stack(
        [
            surface_load(areas, 2e3),
            point_load(len(nodes), int(ids[N_GRID // 2, N_GRID // 2]), (0.0, 0.0, -100e3)),
        ]
    )
    return model, loads


def median_times(fns: dict[str, Callable[[], object]], repeats: int) -> dict[str, float]:
    """Median CPU time in seconds of each function, run round-robin so that a change in the
    machine's load affects all of them alike."""
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.process_time()
            fn()
            times[name].append(time.process_time() - start)
    return {name: statistics.median(t) for name, t in times.items()}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--span", type=float, default=10.0, help="plan side in m")
    parser.add_argument("--rise", type=float, default=2.0, help="height in m")
    args = parser.parse_args(argv)
    tune_process()  # as in a search worker
    model, loads = gridshell(args.span, args.rise)
    asm = assemble(model)
    chol = factorise(asm)
    k_csc = asm.stiffness
    lu = spla.splu(
        k_csc, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
    )
    rhs = loads.reshape(2, -1)[:, asm.free].T
    linear = analyse(model, loads)
    second = analyse(model, loads, second_order=True)

    rows = median_times(
        {
            "assembly (element matrices, DOF maps)": lambda: assemble(model),
            "  COO -> CSC reduced matrix (not on the solver path)": lambda: (
                dataclasses.replace(asm).stiffness
            ),
            "factorisation (node order + banded Cholesky)": lambda: factorise(asm),
            "  of which: unsupported-part check (node graph)": lambda: unheld_part(
                model.n_nodes, model.elements, model.supports.any(axis=1)
            ),
            "  alternative: splu MMD_AT_PLUS_A on the CSC": lambda: spla.splu(
                k_csc,
                permc_spec="MMD_AT_PLUS_A",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            ),
            "linear solve, 2 load cases (banded)": lambda: chol.solve(rhs),
            "  alternative: splu solve, 2 load cases": lambda: lu.solve(rhs),
            "  alternative: spsolve (factorises), 2 load cases": lambda: spla.spsolve(k_csc, rhs),
            "analyse, first order, 2 load cases": lambda: analyse(model, loads),
            "analyse, second order, 2 load cases": lambda: analyse(model, loads, second_order=True),
        },
        args.repeats,
    )
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(
        f"gridshell {args.span:g} m x {args.span:g} m, rise {args.rise:g} m: "
        f"{model.n_nodes} nodes, {model.n_elements} bars, {k_csc.shape[0]} free DOFs, "
        f"bandwidth {chol.bandwidth}; {os.cpu_count()} CPUs, load average {load}"
    )
    print(
        f"second order: {second.iterations.tolist()} back-substitutions, converged "
        f"{second.converged.tolist()}; max |u| first/second order "
        f"{np.abs(linear.displacements[..., :3]).max() * 1e3:.1f}/"
        f"{np.abs(second.displacements[..., :3]).max() * 1e3:.1f} mm"
    )
    print(
        f"CPU time, medians of {args.repeats} round-robin runs; budget for the frame part "
        f"{FRAME_BUDGET_S * 1e3:.0f} ms"
    )
    for name, seconds in rows.items():
        print(f"{name:<54s} {seconds * 1e3:8.2f} ms  {seconds / FRAME_BUDGET_S:5.2f} x budget")
    first, total = (
        rows["analyse, first order, 2 load cases"],
        rows["analyse, second order, 2 load cases"],
    )
    print(f"{'second-order iteration alone (difference)':<54s} {(total - first) * 1e3:8.2f} ms")
    banded = (
        rows["factorisation (node order + banded Cholesky)"]
        + rows["linear solve, 2 load cases (banded)"]
    )
    spsolve = rows["  alternative: spsolve (factorises), 2 load cases"]
    print(f"spsolve / (banded factorise + solve): {spsolve / banded:.2f}")


if __name__ == "__main__":
    main()
