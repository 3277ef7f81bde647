"""The public API's examples run: every name in ``grammar_evo.__all__`` documents itself with a
numpy-style Examples section, and the doctests of the modules that define those names (and of
any other library module with an example) pass.

Examples use ``ge`` (``import grammar_evo as ge``) and ``np`` (numpy) without importing them,
as numpy's and networkx's documentation do; everything else they import themselves.
"""

import doctest
import importlib
import inspect
import io
from pathlib import Path

import numpy as np
import pytest

import grammar_evo as ge

PUBLIC = sorted(set(ge.__all__) - {"__version__"})
PACKAGE = Path(ge.__file__).parent


def modules_with_examples() -> set[str]:
    """The library's modules whose source holds an example (``>>>``), public or not."""
    names = set()
    for path in PACKAGE.rglob("*.py"):
        if ">>> " in path.read_text():
            parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
            names.add(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


MODULES = sorted({*modules_with_examples(), *(getattr(ge, name).__module__ for name in PUBLIC)})
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def test_all_names_exist_and_the_version_is_a_string():
    missing = [name for name in ge.__all__ if not hasattr(ge, name)]
    assert not missing
    assert isinstance(ge.__version__, str) and ge.__version__
    assert set(ge.__all__) <= set(dir(ge))


@pytest.mark.parametrize("name", PUBLIC)
def test_public_name_has_an_examples_section(name):
    doc = inspect.getdoc(getattr(ge, name)) or ""
    assert "\nExamples\n--------\n" in doc and "\n>>> " in doc, f"{name} has no Examples section"


def run_doctests(module) -> tuple[int, int, str]:
    """Run the doctests of ``module``; return (failed, attempted, report)."""
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    out = io.StringIO()
    for test in finder.find(module, module.__name__, extraglobs={"ge": ge, "np": np}):
        runner.run(test, out=out.write)
    result = runner.summarize(verbose=False)
    return result.failed, result.attempted, out.getvalue()


# modules whose examples run a search or an enumeration: seconds each, left to the full suite
SLOW = {"grammar_evo.search.enumeration", "grammar_evo.search.runner", "grammar_evo.spec.summary"}


@pytest.mark.parametrize(
    "module", [pytest.param(m, marks=pytest.mark.slow) if m in SLOW else m for m in MODULES]
)
def test_examples_run(module):
    failed, attempted, report = run_doctests(importlib.import_module(module))
    assert attempted > 0
    assert failed == 0, report


def test_a_wrong_example_fails(tmp_path, monkeypatch):
    path = tmp_path / "wrong_example.py"
    path.write_text(
        'def f():\n    """Examples\n    --------\n    >>> ge.grid(3, 2).n_strips\n    6\n    """\n'
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    failed, attempted, report = run_doctests(importlib.import_module("wrong_example"))
    assert (failed, attempted) == (1, 1) and "Expected:\n    6\nGot:\n    5" in report
