"""The exhaustive enumeration of the gridshell family's g = 20 (#17.1), or as much of it as a
time limit allows.

Runs ``run_enumeration`` (process executor, ``--workers`` workers) into
``runs/out/scale_gridshell20/enumeration``, resuming what is stored there: the store holds the
evaluations and the decode checkpoint the genomes decoded so far, so an enumeration stopped by
``--minutes`` continues where it stopped on the next run. Prints the wall and CPU time, the
peak resident memory of this process and of the largest worker (``getrusage``), and either the
counts of the completed enumeration (genomes, invalid by reason, unique valid designs, front
size; the exact front written to ``analysis/reference/scale_gridshell20_front.csv``) or, when
stopped, the genomes decoded so far and the rate.

Run: ``python -m analysis.benchmarks.enumerate_gridshell20 [--workers 2] [--minutes 40]``.
"""

from __future__ import annotations

import argparse
import pickle
import resource
import signal
import sys
import time
from pathlib import Path

from grammar_evo.config import parse_config
from grammar_evo.design.pareto import non_dominated_mask
from grammar_evo.search.enumeration import DECODED, enumeration_dir, run_enumeration
from grammar_evo.search.store import read_table

ROOT = Path(__file__).resolve().parents[2]
G = 20
FRONT = ROOT / "analysis" / "reference" / f"scale_gridshell{G}_front.csv"


class TimeUp(Exception):
    """Raised in the main thread when the time limit is reached."""


def config_for(workers: int):
    return parse_config(
        {
            "name": f"scale_gridshell{G}",
            "seed": 1,
            "output": str(ROOT / "runs" / "out" / f"scale_gridshell{G}"),
            "problem": {"name": "scale_gridshell", "params": {"g": G}},
            "termination": {"generations": 1},  # a config needs one; enumerating ignores it
            "executor": {"kind": "process", "workers": workers},
        },
        ROOT,
        default_name=f"scale_gridshell{G}",
    )


def decoded_so_far(path: Path) -> tuple[int, int, int]:
    """Genomes decoded, invalid among them and distinct design keys, read off a checkpoint."""
    genomes = invalid = keys = 0
    with open(path, "rb") as f:
        pickle.load(f)
        while True:
            try:
                stop, new_keys, rows = pickle.load(f)
            except (EOFError, pickle.UnpicklingError, ValueError):
                return genomes, invalid, keys
            genomes, keys = stop, keys + len(new_keys)
            invalid += sum(1 for row in rows if row[1] < 0)


def peaks() -> tuple[float, float]:
    """Peak resident MiB of this process and of its largest finished child."""
    main = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return main, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--minutes", type=float, default=40.0, help="stop (resumably) after")
    args = parser.parse_args(argv)
    config = config_for(args.workers)

    def time_up(*_):
        raise TimeUp

    signal.signal(signal.SIGALRM, time_up)
    signal.alarm(max(1, int(args.minutes * 60)))
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        result = run_enumeration(config, resume=True)
    except TimeUp:
        result = None
    signal.alarm(0)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    main_mib, worker_mib = peaks()
    print(
        f"wall {wall:.0f} s, main CPU {cpu:.0f} s, peak main {main_mib:.0f} MiB, "
        f"largest worker {worker_mib:.0f} MiB"
    )
    if result is None:
        checkpoint = enumeration_dir(config) / DECODED
        genomes, invalid, keys = decoded_so_far(checkpoint)
        print(
            f"stopped: {genomes:,} of {2**G:,} genomes decoded ({invalid:,} invalid, "
            f"{keys:,} design keys so far), {genomes / wall:.0f} genomes/s this session "
            f"(resumed decodings counted too); checkpoint {checkpoint}"
        )
        return 1
    designs = read_table(result.run_dir, "designs")
    valid = designs[designs["valid"]].reset_index(drop=True)
    objectives = ["LP", "C", "D", "S"]
    front = valid[non_dominated_mask(valid[objectives].to_numpy(dtype=float))]
    out = front[["design", "genome", *objectives]].assign(key=[k.hex() for k in front["key"]])
    out.to_csv(FRONT, index=False)
    print(
        f"genomes {result.genomes:,}, invalid {sum(result.invalid.values()):,} "
        f"{result.invalid}, unique valid designs {result.valid_designs:,}, "
        f"front {result.front} (written to {FRONT}), evaluator calls "
        f"{result.evaluator_calls:,}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
