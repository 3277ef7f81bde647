"""Indicators against an exact front on hand-made fronts, anytime curves and the comparison
over seeds. Expected values are worked out by hand in the comments, or by brute force."""

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.anytime import (
    anytime_indicators,
    anytime_runs,
    eval_order_from_generations,
    evaluations_to_recall,
)
from analysis.comparison_tables import (
    anytime_bands,
    comparison_table,
    enumeration_reference,
    final_indicators,
    format_comparison,
    quantile,
)
from analysis.indicators import (
    additive_epsilon,
    exact_front,
    hypervolume,
    hypervolume_ratio,
    igd_plus,
    indicator_row,
    recall,
)

# a normalised 2D front: ideal (0, 0), nadir (1, 1); reference point (1.1, 1.1).
# HV by vertical slabs, sorted by f1:
#   (0, 1):     f1 in [0, 0.5],  height 1.1 - 1   = 0.1 -> 0.05
#   (0.5, 0.5): f1 in [0.5, 1],  height 1.1 - 0.5 = 0.6 -> 0.30
#   (1, 0):     f1 in [1, 1.1],  height 1.1       = 1.1 -> 0.11     total 0.46
E = np.array([[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]])
HV_E = 0.46
KEYS = ["a", "b", "c"]


def raw(F):
    """The same points in other units: ideal (10, 100), ranges (2, 50)."""
    return np.array([10.0, 100.0]) + np.asarray(F) * np.array([2.0, 50.0])


def test_hypervolume_of_the_hand_front():
    assert hypervolume(E, [1.1, 1.1]) == pytest.approx(HV_E)
    # one box (0.5, 0.5)-(1.1, 1.1)
    assert hypervolume([[0.5, 0.5]], [1.1, 1.1]) == pytest.approx(0.36)
    # a point on the reference point's boundary adds nothing
    assert hypervolume([[1.1, 0.0]], [1.1, 1.1]) == 0.0
    assert hypervolume(np.empty((0, 2)), [1.1, 1.1]) == 0.0


def test_a_front_against_itself():
    row = indicator_row(KEYS, raw(E), KEYS, raw(E))
    assert row == {
        "hv_ratio": pytest.approx(1.0),
        "igd_plus": 0.0,
        "epsilon": 0.0,
        "recall": 1.0,
        "found": 3,
    }


def test_a_dominated_copy():
    # every point shifted by +0.1 in both normalised objectives
    found = raw(E + 0.1)
    # IGD+: each exact point is 0.1 * sqrt(2) from its copy; epsilon: 0.1
    assert igd_plus(found, raw(E)) == pytest.approx(0.1 * math.sqrt(2))
    assert additive_epsilon(found, raw(E)) == pytest.approx(0.1)
    # (0.1, 1.1) and (1.1, 0.1) touch the reference box: only (0.6, 0.6) counts, 0.5 * 0.5
    assert hypervolume_ratio(found, raw(E)) == pytest.approx(0.25 / HV_E)
    assert recall(["x", "y", "z"], KEYS) == 0.0


def test_a_partial_front():
    found = raw(E[:2])
    # the missing (1, 0) is 0.5 from (0.5, 0.5) in f2 (IGD+ only counts the worse parts):
    # IGD+ = (0 + 0 + 0.5) / 3, epsilon = 0.5
    assert igd_plus(found, raw(E)) == pytest.approx(0.5 / 3)
    assert additive_epsilon(found, raw(E)) == pytest.approx(0.5)
    # HV: (0, 1) over f1 in [0, 0.5] at height 0.1, (0.5, 0.5) over [0.5, 1.1] at 0.6
    assert hypervolume_ratio(found, raw(E)) == pytest.approx((0.05 + 0.36) / HV_E)
    assert recall(KEYS[:2], KEYS) == pytest.approx(2 / 3)


def test_a_three_objective_front_by_inclusion_exclusion():
    # unit vectors, reference 1.1: each box 0.1 * 1.1 * 1.1 = 0.121, pairs overlap in
    # 0.1 * 0.1 * 1.1 = 0.011, all three in 0.1 ** 3: union 0.363 - 0.033 + 0.001 = 0.331
    U = np.eye(3)
    assert hypervolume(U, [1.1] * 3) == pytest.approx(0.331)
    assert hypervolume_ratio(U[:1], U) == pytest.approx(0.121 / 0.331)


def test_an_empty_found_set():
    row = indicator_row([], np.empty((0, 2)), KEYS, E)
    assert row["hv_ratio"] == 0.0 and row["recall"] == 0.0 and row["found"] == 0
    assert row["igd_plus"] == math.inf and row["epsilon"] == math.inf


def test_explicit_ideal_and_nadir():
    # with nadir (2, 2) the front spans [0, 0.5]: the dominated copy by 0.1 is 0.05 away
    assert additive_epsilon(E + 0.1, E, ideal=[0, 0], nadir=[2, 2]) == pytest.approx(0.05)


def test_keys_as_bytes_or_hex():
    assert recall([b"\x01\x02", b"\xff"], ["0102", "abcd"]) == 0.5


def test_bad_inputs():
    with pytest.raises(ValueError, match="empty"):
        igd_plus(E, np.empty((0, 2)))
    with pytest.raises(ValueError, match="objectives"):
        igd_plus(np.ones((2, 3)), E)
    with pytest.raises(ValueError, match="finite"):
        igd_plus([[np.nan, 1.0]], E)
    with pytest.raises(ValueError, match="no design keys"):
        recall(["a"], [])
    with pytest.raises(ValueError, match="found keys"):
        indicator_row(["a"], E, KEYS, E)
    with pytest.raises(TypeError, match="bytes or a hex string"):
        recall([1], KEYS)


def sweep_hypervolume_2d(points, ref):
    """An independent 2D hypervolume: sort by f1 and add the slabs of the staircase."""
    pts = sorted(p for p in map(tuple, points) if p[0] < ref[0] and p[1] < ref[1])
    total, best = 0.0, ref[1]
    for k, (x, y) in enumerate(pts):
        best = min(best, y)
        right = pts[k + 1][0] if k + 1 < len(pts) else ref[0]
        total += (right - x) * (ref[1] - best)
    return total


points_2d = st.lists(
    st.tuples(st.integers(0, 12), st.integers(0, 12)), min_size=1, max_size=14
).map(lambda p: np.array(p, dtype=float) / 10)


@settings(max_examples=60, deadline=None)
@given(points_2d)
def test_hypervolume_matches_a_sweep(P):
    assert hypervolume(P, [1.1, 1.1]) == pytest.approx(sweep_hypervolume_2d(P, (1.1, 1.1)))


def brute_front(F):
    return [i for i, f in enumerate(F) if not any(np.all(g <= f) and np.any(g < f) for g in F)]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(*[st.integers(0, 6)] * 3), min_size=2, max_size=12), st.data())
def test_indicators_on_subsets_of_a_space(points, data):
    P = np.array(points, dtype=float)
    front = brute_front(P)
    keys = [str(i) for i in range(len(P))]
    exact_keys = [keys[i] for i in front]
    sub = data.draw(st.lists(st.integers(0, len(P) - 1), min_size=1, unique=True))
    row = indicator_row([keys[i] for i in sub], P[sub], exact_keys, P[front])
    assert 0 <= row["hv_ratio"] <= 1 + 1e-12 and row["igd_plus"] >= 0 and row["epsilon"] >= 0
    # containing the whole front is perfect, whatever dominated designs come with it
    full = sorted(set(sub) | set(front))
    row = indicator_row([keys[i] for i in full], P[full], exact_keys, P[front])
    assert row["hv_ratio"] == pytest.approx(1.0)
    assert row["igd_plus"] == 0 and row["epsilon"] == 0 and row["recall"] == 1


def test_exact_front_of_a_table_keeps_ties():
    table = pd.DataFrame(
        {
            "key": ["a", "b", "c", "d"],
            "valid": [True, True, True, False],
            "f": [1.0, 1.0, 2.0, np.nan],
            "g": [2.0, 2.0, 3.0, np.nan],
        }
    )
    keys, F = exact_front(table, ["f", "g"])
    assert keys == ["a", "b"] and F.tolist() == [[1, 2], [1, 2]]
    with pytest.raises(ValueError, match="no valid design"):
        exact_front(table[~table["valid"]], ["f", "g"])


# a run over the hand front, in raw units: order 1 an invalid design, 2 a dominated one,
# 3 (0, 1), 4 (1, 0), 5 (0.5, 0.5)
RUN = pd.DataFrame(
    {
        "key": ["x", "y", "a", "c", "b"],
        "eval_order": [1, 2, 3, 4, 5],
        "valid": [False, True, True, True, True],
        "f": raw([[0, 0], [0.6, 0.6], E[0], E[2], E[1]])[:, 0],
        "g": raw([[0, 0], [0.6, 0.6], E[0], E[2], E[1]])[:, 1],
    }
).assign(f=lambda d: d["f"].where(d["valid"]), g=lambda d: d["g"].where(d["valid"]))


def test_anytime_indicators_by_hand():
    curve = anytime_indicators(RUN, ["f", "g"], KEYS, raw(E), budgets=[0, 1, 2, 3, 4, 5, 9])
    assert curve["evaluations"].tolist() == [0, 1, 2, 3, 4, 5, 5]
    assert curve["valid"].tolist() == [0, 0, 1, 2, 3, 4, 4]
    assert curve["recall"].tolist() == pytest.approx([0, 0, 0, 1 / 3, 2 / 3, 1, 1])
    # (0.6, 0.6) alone: a 0.5 * 0.5 box; with (0, 1): + f1 in [0, 0.6] at height 0.1;
    # with (1, 0): + f1 in [1, 1.1] below f2 = 0.6, 0.1 * 0.6; then the whole front
    hv = [0, 0, 0.25, 0.25 + 0.06, 0.31 + 0.06, HV_E, HV_E]
    assert curve["hv_ratio"].tolist() == pytest.approx(np.array(hv) / HV_E)
    # epsilon: (0.6, 0.6) is 0.6 off (0, 1) and (1, 0), 0.1 off (0.5, 0.5)
    assert curve["epsilon"].tolist() == pytest.approx([math.inf, math.inf, 0.6, 0.6, 0.1, 0, 0])
    # IGD+ with (0.6, 0.6) alone: to (0, 1) |(0.6, 0)| = 0.6, to (0.5, 0.5) 0.1*sqrt(2)
    igd2 = (0.6 + 0.1 * math.sqrt(2) + 0.6) / 3
    assert curve["igd_plus"].iloc[2] == pytest.approx(igd2)
    assert curve["igd_plus"].iloc[5] == 0


def test_anytime_matches_the_indicators_of_each_prefix():
    curve = anytime_indicators(RUN, ["f", "g"], KEYS, raw(E))
    assert curve["budget"].tolist() == [1, 2, 3, 4, 5]
    for b, got in zip(curve["budget"], curve.itertuples(), strict=True):
        prefix = RUN[(RUN["eval_order"] <= b) & RUN["valid"]]
        want = indicator_row(prefix["key"].tolist(), prefix[["f", "g"]].to_numpy(), KEYS, raw(E))
        for name in ("hv_ratio", "igd_plus", "epsilon", "recall"):
            assert getattr(got, name) == pytest.approx(want[name])


def test_shared_eval_orders_and_shuffled_rows():
    # one batch of three designs at order 3: nothing is seen before the batch ends
    batch = RUN.assign(eval_order=[1, 2, 3, 3, 3]).sample(frac=1, random_state=3)
    curve = anytime_indicators(batch, ["f", "g"], KEYS, raw(E), budgets=[2, 3])
    assert curve["recall"].tolist() == [0, 1]


def test_evaluations_to_recall():
    assert evaluations_to_recall(RUN, KEYS) == 5
    assert evaluations_to_recall(RUN, KEYS, level=0.5) == 4  # 2 of 3 keys
    assert evaluations_to_recall(RUN[RUN["key"] != "b"], KEYS) == math.inf
    with pytest.raises(ValueError, match="level"):
        evaluations_to_recall(RUN, KEYS, level=0)


def test_eval_order_from_generations():
    designs = pd.DataFrame({"generation": [1, 2, 2, 4, 4, 4]})
    assert eval_order_from_generations(designs)["eval_order"].tolist() == [1, 3, 3, 6, 6, 6]
    with pytest.raises(ValueError, match="missing"):
        eval_order_from_generations(pd.DataFrame({"generation": [1, None]}))


def test_bad_run_tables():
    with pytest.raises(ValueError, match="eval_order"):
        anytime_indicators(RUN.drop(columns="eval_order"), ["f", "g"], KEYS, E)
    with pytest.raises(ValueError, match="1-based"):
        anytime_indicators(RUN.assign(eval_order=0), ["f", "g"], KEYS, E)


def test_quantile_matches_numpy_and_handles_inf():
    rng = np.random.default_rng(0)
    for _ in range(50):
        x = rng.normal(size=rng.integers(1, 12))
        q = rng.random()
        assert quantile(x, q) == pytest.approx(np.quantile(x, q))
    # sorted 1, 2, inf, inf: median between 2 and inf is inf; q25 at 1.75
    assert quantile([1, np.inf, np.inf, 2], 0.5) == math.inf
    assert quantile([1, np.inf, np.inf, 2], 0.25) == pytest.approx(1.75)
    assert math.isnan(quantile([np.nan], 0.5))
    assert quantile([[1, 3, np.nan], [5, 5, 5]], 0.5).tolist() == [2, 5]


def runs_of(orders):
    """(method, seed) → RUN reordered: each entry lists the keys in evaluation order."""
    return {
        ms: RUN.set_index("key")
        .loc[keys]
        .reset_index()
        .assign(eval_order=np.arange(1, len(keys) + 1))
        for ms, keys in orders.items()
    }


RUNS = runs_of(
    {
        ("ga", 1): ["a", "b", "c"],
        ("ga", 2): ["y", "a", "b", "c"],
        ("ga", 3): ["x", "y", "a"],
        ("rs", 1): ["y", "x"],
    }
)


def test_final_indicators_and_the_comparison_table():
    finals = final_indicators(RUNS, ["f", "g"], KEYS, raw(E))
    assert finals["evaluations"].tolist() == [3, 4, 3, 2]
    assert finals["recall"].tolist() == pytest.approx([1, 1, 1 / 3, 0])
    assert finals["evals_to_recall"].tolist() == [3, 4, math.inf, math.inf]
    table = comparison_table(
        finals, enumeration_reference(pd.DataFrame({"valid": [True] * 4 + [False]}))
    )
    assert table["method"].tolist() == ["ga", "rs", "enumeration"]
    ga = table.iloc[0]
    assert ga["runs"] == 3 and ga["full_recall"] == 2
    # recall 1/3, 1, 1: median 1, q25 halfway between 1/3 and 1
    assert ga["recall_median"] == 1 and ga["recall_q25"] == pytest.approx(2 / 3)
    # evaluations to full recall 3, 4, inf: median 4, q75 inf
    assert ga["evals_to_recall_median"] == 4 and ga["evals_to_recall_q75"] == math.inf
    ref = table.iloc[2]
    assert (
        ref["evaluations_median"],
        ref["valid_median"],
        ref["hv_ratio_median"],
        ref["igd_plus_median"],
        ref["recall_median"],
    ) == (5, 4, 1, 0, 1)
    text = format_comparison(table)
    assert text.loc[0, "recall"] == "1 [0.667, 1]" and text.loc[2, "recall"] == "1"


def test_final_indicators_at_a_common_budget():
    finals = final_indicators(RUNS, ["f", "g"], KEYS, raw(E), budget=2)
    # ga 1 saw a, b; ga 2 saw y, a
    assert finals["recall"].tolist()[:2] == pytest.approx([2 / 3, 1 / 3])
    assert finals["evaluations"].tolist() == [2, 2, 2, 2]


def test_anytime_runs_and_bands():
    curves = anytime_runs(RUNS, ["f", "g"], KEYS, raw(E))
    assert curves["budget"].max() == 4 and len(curves) == 4 * 4
    # a run that stopped keeps its last values
    last = curves[(curves["method"] == "rs") & (curves["budget"] == 4)].iloc[0]
    assert last["evaluations"] == 2 and last["recall"] == 0
    bands = anytime_bands(curves)
    ga3 = bands[(bands["method"] == "ga") & (bands["budget"] == 3)].iloc[0]
    # recall after 3 evaluations: ga 1 -> 1, ga 2 -> 2/3, ga 3 -> 1/3
    assert ga3["recall_median"] == pytest.approx(2 / 3)
    assert ga3["recall_q25"] == pytest.approx(0.5) and ga3["recall_q75"] == pytest.approx(5 / 6)
    with pytest.raises(ValueError, match="no runs"):
        anytime_runs({}, ["f", "g"], KEYS, E)
