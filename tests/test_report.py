"""Reports: every table parses back from its CSV and from the HTML, every figure is embedded,
a whole comparison report is built from a toy enumeration and small real searches, and a run
directory's report is written from its store."""

import base64
import math
import re
from html.parser import HTMLParser

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from analysis.baseline import enumerate_problem
from analysis.document import Section, comparison_sections, run_sections, write_document
from analysis.figures import save_figure
from analysis.indicators import exact_front, key_strings
from analysis.run_report import write_run_report
from grammar_evo.config import parse_config
from grammar_evo.design.registry import get_problem
from grammar_evo.search import run_enumeration, run_search
from grammar_evo.search.records import Record
from grammar_evo.search.results import genome_from_csv
from grammar_evo.search.store import STORE_NAME, Store, read_table

# the paper table's CSV: named after its whole section heading
PAPER_CSV = "designs_metrics_normalised_by_the_maximum_pareto_and_0_95_pareto_flags.csv"


class Page(HTMLParser):
    """The tables (rows of cell texts) and image sources of an HTML page."""

    def __init__(self, text):
        super().__init__()
        self.tables, self.images, self.links, self._cell = [], [], [], None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self._cell = ""
        elif tag == "img":
            self.images.append(attrs["src"])
        elif tag == "a":
            self.links.append(attrs["href"])

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self.tables[-1][-1].append(self._cell)
            self._cell = None


def same_cell(text, value):
    """A cell shows a value: floats to 4 significant digits, NaN blank."""
    if isinstance(value, float | np.floating):
        return text == "" if math.isnan(value) else math.isclose(float(text), value, rel_tol=1e-3)
    return text == str(value)


def assert_html_table(rows, df):
    shown = df.reset_index() if df.index.name is not None else df
    assert rows[0] == [str(c) for c in shown.columns]
    assert len(rows) == len(shown) + 1
    for got, want in zip(rows[1:], shown.itertuples(index=False), strict=True):
        assert all(same_cell(t, v) for t, v in zip(got, want, strict=True)), (got, want)


def a_figure(path):
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [1, 0])
    return save_figure(fig, path)


PLAIN = pd.DataFrame(
    {
        "name": ["a|b", "<c>", "d"],
        "x": [1.23456789, np.nan, -2.5],
        "ok": [True, False, True],
        "n": [1, 2, 3],
    }
)
INDEXED = pd.DataFrame(
    {"f_norm": [0.5, 1.0], "pareto": [True, False]}, index=pd.Index(["d1", "d2"], name="design")
)


def test_tables_text_and_figures_round_trip(tmp_path):
    figure = a_figure(tmp_path / "fig" / "line")
    other = tmp_path / "data.txt"
    other.write_text("raw")
    sections = [
        ("Summary", "Some `code` here.\n\n- one item\n- another"),
        Section("Tables", (PLAIN, INDEXED)),
        ("Tables", [INDEXED]),  # the same heading again: a third CSV name
        ("Figure", [*figure, other]),
    ]
    files = write_document(tmp_path / "out", "A <report>", sections)
    assert all(p.is_file() and p.stat().st_size > 0 for p in files.paths)
    assert [p.name for p in files.tables] == ["tables.csv", "tables_2.csv", "tables_3.csv"]
    pd.testing.assert_frame_equal(pd.read_csv(files.tables[0]), PLAIN)
    for path in files.tables[1:]:
        pd.testing.assert_frame_equal(pd.read_csv(path, index_col="design"), INDEXED)

    page = Page(files.html.read_text())
    assert len(page.tables) == 3
    assert_html_table(page.tables[0], PLAIN)
    assert_html_table(page.tables[1], INDEXED)
    # self-contained: the one image is the PNG itself; the SVG and the other file are links
    assert len(page.images) == 1 and page.images[0].startswith("data:image/png;base64,")
    assert base64.b64decode(page.images[0].split(",", 1)[1]) == figure[0].read_bytes()
    assert page.links == ["../fig/line.svg", "../data.txt"]
    text = files.html.read_text()
    assert "<code>code</code>" in text and "<li>another</li>" in text
    assert "A &lt;report&gt;" in text and "&lt;c&gt;" in text

    md = files.markdown.read_text()
    assert md.startswith("# A <report>\n")
    assert "| name | x | ok | n |" in md and "| a\\|b | 1.235 | True | 1 |" in md
    assert "| design | f_norm | pareto |" in md
    assert "![line](../fig/line.png) ([SVG](../fig/line.svg))\n\n[data.txt](../data.txt)" in md


def test_long_tables_are_cut_in_the_page_only(tmp_path):
    df = pd.DataFrame({"i": range(10)})
    files = write_document(tmp_path, "t", [("Long", df)], max_rows=3)
    assert len(pd.read_csv(files.tables[0])) == 10
    assert len(Page(files.html.read_text()).tables[0]) == 4
    assert "3 of 10 rows shown" in files.markdown.read_text()


def test_bad_sections(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing"):
        write_document(tmp_path, "t", [("F", tmp_path / "nope.png")])
    with pytest.raises(TypeError, match="DataFrame, str, Path or HtmlBlock"):
        write_document(tmp_path, "t", [("F", 3)])
    with pytest.raises(TypeError, match="heading"):
        write_document(tmp_path, "t", ["just text"])


@pytest.fixture(scope="module")
def toy_runs(tmp_path_factory):
    """The toy comb with 3 teeth (10 designs, one rejected by the evaluator): its enumeration
    and small nsga2 and random searches on two seeds each, in the order their stores kept."""
    problem = {"name": "toy", "params": {"teeth": 3, "reject_faces": 3}}
    enum = enumerate_problem(get_problem("toy", **problem["params"]))
    tmp = tmp_path_factory.mktemp("runs")
    runs = {}
    for algorithm in ("nsga2", "random"):
        for seed in (1, 2):
            config = parse_config(
                {
                    "name": f"{algorithm}{seed}",
                    "seed": seed,
                    "output": str(tmp / f"{algorithm}-{seed}"),
                    "problem": problem,
                    "algorithm": {"name": algorithm, "pop_size": 4},
                    "termination": {"unique_evaluations": 6},
                    "executor": {"kind": "serial"},
                }
            )
            runs[(algorithm, seed)] = read_table(run_search(config).run_dir, "designs")
    return enum, runs


@pytest.mark.slow
def test_a_comparison_report_end_to_end(toy_runs, tmp_path):
    enum, runs = toy_runs
    objectives = list(enum.problem.objectives)
    sections = comparison_sections(enum.table, runs, objectives, tmp_path, budget=6)
    sections += run_sections(
        runs[("nsga2", 1)],
        objectives,
        tmp_path,
        {"seed": 1},
        exact=exact_front(enum.table, objectives),
    )
    files = write_document(tmp_path, "Toy comparison", sections)

    tables = {p.name: pd.read_csv(p) for p in files.tables}
    page = Page(files.html.read_text())
    assert len(page.tables) == len(tables)
    figures = sorted(tmp_path.glob("*.png"))
    assert len(figures) == 5 and len(page.images) == 5
    assert all(p.stat().st_size > 0 and p.with_suffix(".svg").stat().st_size > 0 for p in figures)

    # the exact front, independently: valid designs that no valid design dominates
    valid = enum.table[enum.table["valid"]]
    F = valid[objectives].to_numpy()
    exact = {
        k
        for k, f in zip(valid["key"], F, strict=True)
        if not any(np.all(g <= f) and np.any(g < f) for g in F)
    }
    numbers = tables["comparison_over_seeds_numbers.csv"].set_index("method")
    ref = numbers.loc["enumeration"]
    assert (ref["evaluations_median"], ref["valid_median"]) == (len(enum.table), len(valid))
    assert (ref["hv_ratio_median"], ref["igd_plus_median"], ref["recall_median"]) == (1, 0, 1)
    finals = tables["final_indicators_of_every_run.csv"]
    for row in finals.itertuples():
        run = runs[(row.method, row.seed)]
        seen = run[(run["eval_order"] <= 6) & run["valid"]]
        assert row.recall == pytest.approx(len(exact & set(key_strings(seen["key"]))) / len(exact))
        assert 0 <= row.hv_ratio <= 1 and row.evaluations <= 6
    assert set(numbers.index) == {"nsga2", "random", "enumeration"}
    anytime = pd.read_csv(tmp_path / "anytime.csv")
    assert set(anytime["method"]) == {"nsga2", "random"}
    assert (
        anytime.groupby(["method", "seed"])["recall"]
        .apply(lambda r: r.is_monotonic_increasing)
        .all()
    )
    # the run's own section: its indicators, and the paper table with summary rows
    one = tables["indicators_against_the_exact_front.csv"].iloc[0]
    assert one["found"] == int(runs[("nsga2", 1)]["valid"].sum())
    paper = tables[PAPER_CSV]
    assert list(paper["design"].iloc[-4:]) == ["min.", "max.", "avg.", "st. dev."]


def dominated(f, F):
    return any(np.all(g <= f) and np.any(g < f) for g in F)


@pytest.mark.slow
def test_a_run_directory_report(tmp_path):
    config = parse_config(
        {
            "name": "runs",
            "seeds": [1, 2],
            "output": str(tmp_path / "out"),
            "problem": {"name": "toy", "params": {"teeth": 3, "reject_faces": 3}},
            "algorithm": {"pop_size": 4},
            "termination": {"generations": 3},
            "executor": {"kind": "serial"},
        }
    )
    enumeration = read_table(run_enumeration(config).run_dir, "designs")
    result = run_search(config, 2)  # an enumeration beside it
    run_dir = result.run_dir
    assert write_run_report(run_dir) == run_dir / "report.md" and run_dir.name == "seed-2"
    designs = read_table(run_dir, "designs")
    valid = designs[designs["valid"]]
    objectives = ["faces", "singular", "inv_length"]
    F = valid[objectives].to_numpy()
    front = {d for d, f in zip(valid["design"], F, strict=True) if not dominated(f, F)}

    assert set(pd.read_csv(run_dir / "designs.csv")["design"]) == set(designs["design"])
    assert set(pd.read_csv(run_dir / "front.csv")["design"]) == front
    paper = pd.read_csv(run_dir / PAPER_CSV)
    assert list(paper["design"].iloc[-4:]) == ["min.", "max.", "avg.", "st. dev."]
    body = paper.iloc[:-4].set_index("design")
    assert set(body.index) == set(valid["design"])
    for design, faces in zip(valid["design"], valid["faces"], strict=True):
        # the table rounds to 2 decimals
        assert body.loc[design, "faces_norm"] == pytest.approx(faces / F[:, 0].max(), abs=0.0051)
        assert body.loc[design, "pareto"] == (design in front)
    summary = pd.read_csv(run_dir / "run_summary.csv").set_index("item")["value"]
    assert summary["exact front"] == "../enumeration" and summary["pareto"] == str(len(front))
    gens = pd.read_csv(run_dir / "generations.csv")
    assert list(gens["generation"]) == [1, 2, 3]

    # indicators against the exact front of the enumeration beside the run
    E = enumeration.loc[enumeration["valid"], objectives].to_numpy()
    exact = {
        k
        for k, f in zip(enumeration.loc[enumeration["valid"], "key"], E, strict=True)
        if not dominated(f, E)
    }
    row = pd.read_csv(run_dir / "indicators_against_the_exact_front.csv").iloc[0]
    assert row["recall"] == pytest.approx(len(exact & set(valid["key"])) / len(exact))
    assert 0 < row["hv_ratio"] <= 1 + 1e-12  # on the enumeration's values

    text = (run_dir / "report.html").read_text()
    page = Page(text)
    pngs = sorted(run_dir.glob("*.png"))
    assert [p.stem for p in pngs] == ["objectives", "pareto_designs"]
    # every Pareto design pictured, each picture embedded once
    pictures = sorted((run_dir / "designs").glob("*.png"))
    assert {p.stem for p in pictures} == {f"design_{d}" for d in front}
    assert sorted(base64.b64decode(src.split(",", 1)[1]) for src in page.images) == sorted(
        p.read_bytes() for p in pngs + pictures
    )
    assert len(page.tables) == len(list(run_dir.glob("*.csv")))
    # one file that opens offline: nothing is loaded from elsewhere
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", text)
    assert "<script src" not in text and 'class="explorer-data"' in text

    # the tables round-trip through a plain read_csv: genomes stay text
    stored = dict(zip(designs["design"], designs["genome"], strict=True))
    for name in ("front.csv", "designs.csv"):
        table = pd.read_csv(run_dir / name)
        assert table["genome"].map(type).eq(str).all()
        assert {
            d: genome_from_csv(g) for d, g in zip(table["design"], table["genome"], strict=True)
        } == {d: stored[d] for d in table["design"]}


def test_a_report_without_the_normalised_table(tmp_path):
    with Store.create(
        tmp_path / STORE_NAME,
        kind="search",
        problem="p",
        objectives=("a", "b"),
        seed=1,
        config={"problem": {"name": "p"}},
        executor={},
    ) as store:
        for key, a, b in ((b"x", -1.0, 2.0), (b"y", -2.0, 3.0), (b"z", -0.5, 1.0)):
            store.add_record(Record(key, (True,), True, None, {"a": a, "b": b}), 1)
        store.finish("completed", "done", generations=1, n_eval=3, unique_designs=3, invalid={})
    text = write_run_report(tmp_path).read_text()
    assert "maximum over the valid designs is not positive" in text
    assert not list(tmp_path.glob("*.png"))
    # no design dominates another: each pair trades a against b
    assert len(pd.read_csv(tmp_path / "front.csv")) == 3
