"""The stored exact fronts (analysis/reference/*_front.csv) are fronts: one row per design,
no row dominated by another, genomes of the member's length."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

REFERENCE = Path(__file__).resolve().parents[1] / "analysis" / "reference"
FRONTS = sorted(REFERENCE.glob("*_front.csv"))
OBJECTIVES = {"scale": ["L", "E_M", "E_P"], "scale_gridshell": ["LP", "C", "D", "S"]}


def member(path: Path) -> tuple[str, int]:
    family, g = re.fullmatch(r"([a-z_]+?)(\d+)_front\.csv", path.name).groups()
    return family, int(g)


def test_every_enumerated_member_has_its_front():
    names = {member(p) for p in FRONTS}
    assert {("scale", g) for g in (8, 12, 16)} <= names
    assert {("scale_gridshell", g) for g in (8, 12, 16)} <= names


@pytest.mark.parametrize("path", FRONTS, ids=lambda p: p.name)
def test_a_stored_front_is_non_dominated(path):
    family, g = member(path)
    front = pd.read_csv(path, dtype={"genome": str})
    F = front[OBJECTIVES[family]].to_numpy(dtype=float)
    assert len(front) and np.isfinite(F).all()
    assert front["key"].is_unique and front["design"].is_unique
    assert all(len(x) == g and set(x) <= {"0", "1"} for x in front["genome"])
    # brute force: row j dominates row i when no worse everywhere and better somewhere
    no_worse = (F[None, :, :] <= F[:, None, :]).all(axis=2)
    better = (F[None, :, :] < F[:, None, :]).any(axis=2)
    assert not (no_worse & better).any()
