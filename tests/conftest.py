"""Shared fixtures: the ``../shared`` folder beside the checkout, and its COMPAS examples."""

from pathlib import Path

import pytest

from grammar_evo.runtime import single_blas_thread

# as in the CLI and the workers: the evaluators run many times slower when BLAS threads fight
# over the cores
single_blas_thread()

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
EXAMPLES = SHARED / "data" / "compas_examples"


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    if not SHARED.is_dir():
        pytest.skip(f"shared data folder {SHARED} is absent (it sits beside the checkout in CI)")
    return SHARED


@pytest.fixture(scope="session")
def examples_dir(shared_dir: Path) -> Path:
    if not EXAMPLES.is_dir():
        pytest.skip(f"COMPAS examples folder {EXAMPLES} is absent")
    return EXAMPLES
