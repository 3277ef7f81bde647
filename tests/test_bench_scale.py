"""bench_scale's growth tables: fronts after a budget, the union front by design, run paths."""

import pandas as pd

from analysis.benchmarks.bench_scale import (
    ROOT,
    against_union,
    front_after,
    run_dir,
    union_front,
)

OBJ = ["A", "B"]


def _designs(rows):
    """A designs table of (key, valid, A, B, eval_order) rows."""
    return pd.DataFrame(rows, columns=["key", "valid", "A", "B", "eval_order"])


def test_front_after_takes_the_first_evaluations_in_evaluation_order():
    designs = _designs(
        [
            (b"late", True, 0.0, 0.0, 3),  # dominates everything, but evaluated last
            (b"p", True, 1.0, 2.0, 0),
            (b"q", True, 2.0, 1.0, 2),
            (b"bad", False, -5.0, -5.0, 1),  # invalid: never on a front
            (b"r", True, 2.0, 3.0, 4),
        ]
    )
    assert set(front_after(designs, OBJ, 3)["key"]) == {b"p", b"q"}
    assert set(front_after(designs, OBJ, 2)["key"]) == {b"p"}
    assert set(front_after(designs, OBJ, 5)["key"]) == {b"late"}


def test_union_front_counts_a_design_found_by_several_runs_once():
    # run 2 evaluated design a from another genome: metrics off by 1e-9, the copies mutually
    # non-dominated (better A, worse B); c is dominated by b, d by nothing
    run1 = _designs([(b"a", True, 1.0, 2.0, 0), (b"b", True, 2.0, 1.0, 1)])
    run2 = _designs(
        [
            (b"a", True, 1.0 - 1e-9, 2.0 + 1e-9, 0),
            (b"c", True, 3.0, 1.5, 1),
            (b"d", True, 0.5, 4.0, 2),
        ]
    )
    union = union_front([run1, run2], OBJ)
    assert sorted(union["key"]) == [b"a", b"b", b"d"]
    assert union.set_index("key").loc[b"a", "A"] == 1.0  # the first front's copy


def test_runs_past_the_first_budget_get_their_own_directories():
    member = ROOT / "runs" / "out" / "scale_gridshell24"
    assert run_dir("scale_gridshell", 24, "screened NSGA-II", 3, 1000) == member / "screened-3"
    assert run_dir("scale_gridshell", 24, "random", 1, 250) == member / "random-1"
    assert run_dir("scale_gridshell", 24, "random", 1, 5000) == member / "random-1-5000"


def test_against_union_counts_the_front_designs_on_the_union_by_key():
    # keys that differ only by a trailing NUL byte are different designs
    union = _designs([(b"k\x00", True, 0.0, 1.0, 0), (b"m", True, 1.0, 0.0, 1)])
    front = _designs([(b"k", True, 0.0, 1.0, 0), (b"m", True, 1.0, 0.0, 1)])
    stats = against_union(front, union, OBJ)
    assert stats["front"] == 2
    assert stats["in union front"] == 1
    assert stats["union front"] == 2
    assert stats["hv vs union"] == 1.0  # the same points
    half = against_union(front.iloc[[1]], union, OBJ)
    # normalised by the union to [0, 1]², reference 1.1: the union covers
    # 1.1² − 1 = 0.21, the point (1, 0) alone 0.1 · 1.1 = 0.11
    assert abs(half["hv vs union"] - 0.11 / 0.21) < 1e-12
