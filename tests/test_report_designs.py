"""`grammar-evo report`: the Pareto designs are pictured by default, every design with
--all-designs (an evaluation-invalid one too); a report of a problem that cannot be built here
still has its explorer and says why it has no pictures."""

import pandas as pd
import pytest

import grammar_evo as ge
from analysis.run_report import write_run_report
from grammar_evo.cli import main
from grammar_evo.search.records import Record
from grammar_evo.search.store import STORE_NAME, Store


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    config = ge.parse_config(
        {
            "name": "pictures",
            "seed": 2,
            "output": str(tmp_path_factory.mktemp("run")),
            "problem": {"name": "toy", "params": {"teeth": 3, "reject_faces": 3}},
            "executor": {"kind": "serial"},
            "algorithm": {"pop_size": 6},
            "termination": {"generations": 3},
        }
    )
    return ge.run_search(config).run_dir


def pictured(run_dir):
    return {p.stem.removeprefix("design_") for p in (run_dir / "designs").glob("*.png")}


@pytest.mark.slow
@pytest.mark.slow
def test_pareto_designs_by_default_and_every_design_on_request(run_dir, capsys):
    run = ge.load_run(run_dir)
    assert main(["report", str(run_dir)]) == 0
    assert pictured(run_dir) == set(run.front["design"])
    assert set(run.front["design"]) < set(run.designs["design"])
    assert "--all-designs` pictures every design" in (run_dir / "report.md").read_text()

    assert main(["report", str(run_dir), "--all-designs"]) == 0
    assert pictured(run_dir) == set(run.designs["design"])
    assert not run.designs["valid"].all()  # the rejected design is pictured too
    text = (run_dir / "report.md").read_text()
    assert f"The pictures of every design ({len(run.designs)})" in text
    assert "report: " in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.slow
def test_a_problem_not_registered_here_gives_no_pictures_but_the_explorer(tmp_path):
    with Store.create(
        tmp_path / STORE_NAME,
        kind="search",
        problem="elsewhere",
        objectives=("a", "b"),
        seed=1,
        config={"problem": {"name": "elsewhere"}},
        executor={},
    ) as store:
        for key, a, b in ((b"x", 1.0, 2.0), (b"y", 2.0, 1.0)):
            store.add_record(Record(key, (True,), True, None, {"a": a, "b": b}), 1)
        store.finish("completed", "done", generations=1, n_eval=2, unique_designs=2, invalid={})
    text = write_run_report(tmp_path).read_text()
    assert "No pictures of the designs: the run's problem cannot be built here" in text
    assert "'elsewhere'" in text and not (tmp_path / "designs").exists()
    assert 'class="explorer-data"' in (tmp_path / "report.html").read_text()
    assert len(pd.read_csv(tmp_path / "front.csv")) == 2
