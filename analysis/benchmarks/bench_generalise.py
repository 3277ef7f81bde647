"""Which search settings generalise: in-sample and leave-one-problem-out over enumerated problems.

Every candidate setting (:data:`SETTINGS`: an algorithm config as a function of the budget,
never of the problem) runs on every enumerated problem (:data:`analysis.benchmarks.served.
PROBLEMS`) over ``--seeds`` seeds at budgets of 5 % and 10 % of the valid unique designs, its
evaluations and decodings served from the enumeration (:func:`analysis.benchmarks.bench_search.
served_search`). Each run is scored by recall of the exact Pareto designs and hypervolume
ratio; its cost is counted twice: full evaluations, and CPU time (recorded evaluation seconds
of the designs evaluated plus the genomes decoded × the median decode CPU time) as a share of
the evaluation time of every valid design.

The rule that chooses a setting: the highest mean, over the problems it may see, of the
median recall at both budgets (ties: mean median hypervolume ratio). In-sample it sees every
problem; leave-one-problem-out, every problem but the one it is scored on.

Run ``python -m analysis.benchmarks.bench_generalise [--seeds 5]``; results go to
``runs/out/generalise/runs.csv`` (rerunning skips what is there) and the tables to stdout.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import pandas as pd

from analysis.benchmarks.bench_scale import write_section
from analysis.benchmarks.bench_search import served_search
from analysis.benchmarks.common import tune_process
from analysis.benchmarks.served import OUT, PROBLEMS, Enumerated, load
from analysis.indicators import hypervolume_ratio, recall
from grammar_evo.config import AlgorithmConfig

SHARES = (0.05, 0.10)
RESULTS = OUT / "generalise" / "runs.csv"


def _batch(budget: int, divisor: int, cap: int = 12) -> int:
    return max(2, min(cap, budget // divisor))


def screened(divisor: int, pool: int, neighbours: bool) -> Callable[[int], AlgorithmConfig]:
    """Screened NSGA-II: ``budget // divisor`` designs a generation (2 to 12)."""

    def make(budget: int) -> AlgorithmConfig:
        b = _batch(budget, divisor)
        return AlgorithmConfig(
            name="nsga2", pop_size=b, screen=True, pool=pool, neighbours=neighbours
        )

    return make


SETTINGS: dict[str, Callable[[int], AlgorithmConfig]] = {
    "random": lambda b: AlgorithmConfig(name="random", pop_size=_batch(b, 4, 24)),
    "nsga2": lambda b: AlgorithmConfig(name="nsga2", pop_size=max(4, min(24, b // 4))),
    "surrogate": lambda b: AlgorithmConfig(name="surrogate", pop_size=_batch(b, 4), pool=40),
    **{
        f"screen/{d}/{p}/{'nb' if n else 'no'}": screened(d, p, n)
        for d in (10, 30)
        for p in (5, 20)
        for n in (True, False)
    },
}


def budget_of(enum: Enumerated, share: float) -> int:
    """At most ``share`` of the valid unique designs, at least one."""
    return max(1, int(share * enum.n_valid))


def one_run(enum: Enumerated, setting: str, share: float, seed: int) -> dict:
    budget = budget_of(enum, share)
    t0 = time.process_time()
    keys, n_decoded = served_search(
        enum.problem, enum.records, enum.decoded, SETTINGS[setting](budget), seed, budget
    )
    driver = time.process_time() - t0
    eval_cpu = sum(enum.records[k].seconds for k in keys)
    return {
        "problem": enum.name,
        "setting": setting,
        "share": share,
        "seed": seed,
        "budget": budget,
        "front": len(enum.exact),
        "unique": len(keys),
        "recall": recall(keys, enum.exact),
        "hv": hypervolume_ratio(enum.objectives_of(keys), enum.objectives_of(enum.exact)),
        "decoded": n_decoded,
        "driver_s": driver,
        "cpu_share": (eval_cpu + n_decoded * enum.decode_seconds) / enum.eval_seconds,
    }


def run_all(problems, settings, seeds: int) -> pd.DataFrame:
    """Every (problem, setting, share, seed) not yet in :data:`RESULTS`, appended to it."""
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    done = pd.read_csv(RESULTS) if RESULTS.exists() else pd.DataFrame()
    have = (
        set(zip(done["problem"], done["setting"], done["share"], done["seed"], strict=True))
        if len(done)
        else set()
    )
    for name in problems:
        todo = {
            (setting, share, seed)
            for setting in settings
            for share in SHARES
            for seed in range(1, seeds + 1)
            if (name, setting, share, seed) not in have
        }
        if not todo:  # its enumeration need not even be stored any more
            continue
        enum = load(name)
        for setting in settings:
            for share in SHARES:
                rows = [
                    one_run(enum, setting, share, seed)
                    for seed in range(1, seeds + 1)
                    if (setting, share, seed) in todo
                ]
                if rows:
                    pd.DataFrame(rows).to_csv(
                        RESULTS, mode="a", header=not RESULTS.exists(), index=False
                    )
    return pd.read_csv(RESULTS)


def medians(runs: pd.DataFrame) -> pd.DataFrame:
    """Median over seeds per (problem, setting, share)."""
    cols = ["recall", "hv", "unique", "decoded", "cpu_share", "driver_s", "budget", "front"]
    return runs.groupby(["problem", "setting", "share"])[cols].median().reset_index()


def choose(med: pd.DataFrame, problems) -> str:
    """The rule: the setting with the highest mean median recall over ``problems`` and both
    budgets, ties broken by the mean median hypervolume ratio (random search excluded)."""
    seen = med[med["problem"].isin(problems) & (med["setting"] != "random")]
    score = seen.groupby("setting")[["recall", "hv"]].mean()
    return score.sort_values(["recall", "hv"], ascending=False).index[0]


def _row(med: pd.DataFrame, problem: str, setting: str) -> dict:
    row = {"problem": problem, "setting": setting}
    for share in SHARES:
        m = med[(med["problem"] == problem) & (med["setting"] == setting)]
        m = m[m["share"] == share].iloc[0]
        pct = f"{share:.0%}"
        row |= {
            f"budget {pct}": int(m["budget"]),
            f"max recall {pct}": min(1.0, m["budget"] / m["front"]),
            f"recall {pct}": m["recall"],
            f"HV {pct}": m["hv"],
            f"CPU {pct}": m["cpu_share"],
        }
    rnd = med[(med["problem"] == problem) & (med["setting"] == "random") & (med["share"] == 0.05)]
    row["random recall 5%"] = rnd["recall"].iloc[0]
    row["front"] = int(m["front"])
    return row


def tables(runs: pd.DataFrame) -> tuple:
    """The in-sample choice, its table, the leave-one-problem-out table, every setting's
    mean median recall and the median recalls per problem."""
    med = medians(runs)
    problems = sorted(med["problem"].unique())
    # only settings run on every problem (and both budgets) compete
    complete = med.groupby("setting")["problem"].count() == 2 * len(problems)
    med = med[med["setting"].isin(complete[complete].index)]
    best = choose(med, problems)
    inside = pd.DataFrame([_row(med, p, best) for p in problems])
    loo = pd.DataFrame(
        [_row(med, p, choose(med, [q for q in problems if q != p])) for p in problems]
    )
    summary = med.pivot_table(index="setting", columns="share", values="recall", aggfunc="mean")
    per_problem = med.pivot_table(index="problem", columns=["setting", "share"], values="recall")
    per_problem.columns = [f"{a} {b:.0%}" for a, b in per_problem.columns]
    return best, inside, loo, summary, per_problem.reset_index()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", default=",".join(PROBLEMS))
    parser.add_argument("--settings", default=",".join(SETTINGS))
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--write", action="store_true", help="into analysis/scale_results.md")
    args = parser.parse_args(argv)
    tune_process()
    runs = run_all(args.problems.split(","), args.settings.split(","), args.seeds)
    best, inside, loo, summary, per_problem = tables(runs)
    seeds = runs["seed"].nunique()
    text = "\n\n".join(
        [
            f"## Search settings chosen by a rule ({seeds} seeds, medians)",
            f"In-sample (the rule sees every problem): `{best}`.",
            inside.round(3).to_markdown(index=False),
            "Leave-one-problem-out (the rule sees every problem but the row's):",
            loo.round(3).to_markdown(index=False),
            "Every setting's mean median recall over the problems, by budget share:",
            summary.round(3).to_markdown(),
            "Median recall per problem, setting and budget share:",
            per_problem.round(3).to_markdown(index=False),
        ]
    )
    print(text)
    if args.write:
        write_section("generalise", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
