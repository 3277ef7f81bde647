"""Experiment configs: the shipped files validate; every mistake names its key and the allowed
values."""

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar_evo.config import load_config, parse_config, parse_duration
from grammar_evo.errors import ConfigError

RUNS = Path(__file__).resolve().parents[1] / "runs"
MINIMAL = {"problem": {"name": "toy"}, "termination": {"generations": 3}}


def config(**sections):
    data = {**MINIMAL}
    for name, value in sections.items():
        data[name] = {**data.get(name, {}), **value} if isinstance(value, dict) else value
    return parse_config(data, base=Path("/base"))


@pytest.mark.parametrize("name", ["gridshell", "pillow", "toy"])
def test_shipped_configs_validate(name):
    c = load_config(RUNS / f"{name}.toml")
    assert c.name == name and c.problem.name == name
    # outputs are read from the config's directory, whatever the working directory
    assert c.output == RUNS / "out" / name
    assert c.run_dir(c.seeds[0]) == c.output
    assert c.operators.sampling == "binary_random" and c.operators.mutation == "bitflip"


def test_defaults():
    c = config()
    assert c.algorithm.name == "nsga2" and c.algorithm.duplicates == "key"
    assert c.algorithm.reject_evaluated
    assert c.seeds == (1,) and c.executor.kind == "process" and c.executor.workers is None
    assert c.output == Path("/base/out/run")
    assert c.termination.generations == 3 and c.termination.wall_time is None


@pytest.mark.parametrize(("sections", "words"), [
    ({"algorithm": {"name": "ga"}}, ["[algorithm] name", "nsga2", "nsga3", "smsemoa", "moead",
                                     "random", "'ga'"]),
    ({"operators": {"crossover": "sbx"}}, ["[operators] crossover", "uniform", "two_point",
                                           "hux", "'sbx'"]),
    ({"operators": {"mutation": "pm"}}, ["[operators] mutation", "bitflip"]),
    ({"operators": {"crosover": "hux"}}, ["[operators]", "'crosover'", "crossover_prob"]),
    ({"operators": {"mutation_prob": 1.5}}, ["[operators] mutation_prob", "[0, 1]"]),
    ({"algorithm": {"pop_size": 1}}, ["[algorithm] pop_size", ">= 2"]),
    ({"algorithm": {"pop_size": True}}, ["[algorithm] pop_size", "int"]),
    ({"algorithm": {"pop_size": "ten"}}, ["[algorithm] pop_size", "int", "'ten'"]),
    ({"algorithm": {"ref_partitions": 3}}, ["ref_partitions", "nsga3, moead", "nsga2"]),
    ({"algorithm": {"name": "moead", "pop_size": 10}}, ["pop_size", "moead"]),
    ({"algorithm": {"duplicates": "genome", "reject_evaluated": True}},
     ["reject_evaluated", "'key'"]),
    ({"termination": {"generation": 3}}, ["[termination]", "'generation'", "generations"]),
    ({"termination": {"wall_time": "soon"}}, ["[termination] wall_time", "'90s'"]),
    ({"executor": {"kind": "mpi"}}, ["[executor] kind", "serial", "process", "dask"]),
    ({"executor": {"kind": "serial", "workers": 2}}, ["workers", "'process'"]),
    ({"executor": {"scheduler": "tcp://h:1"}}, ["scheduler", "'dask'"]),
    ({"seeds": []}, ["seeds", "non-empty list"]),
    ({"seeds": [1, 1]}, ["seeds", "distinct"]),
    ({"seed": 1, "seeds": [2]}, ["seed or seeds"]),
    ({"colour": "red"}, ["top level", "'colour'", "problem"]),
    ({"name": "a b"}, ["name", "'a b'"]),
])
def test_errors_name_the_key_and_the_allowed_values(sections, words):
    with pytest.raises(ConfigError) as err:
        config(**sections)
    for word in words:
        assert word in str(err.value)


def test_missing_problem_and_termination():
    with pytest.raises(ConfigError, match=r"\[problem\]"):
        parse_config({"termination": {"generations": 1}})
    with pytest.raises(ConfigError, match="generations, unique_evaluations, wall_time"):
        parse_config({"problem": {"name": "toy"}})
    with pytest.raises(ConfigError, match=r"\[problem\] name"):
        parse_config({"problem": {"params": {}}, "termination": {"generations": 1}})


def test_load_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[problem]\nname = 'toy'\n[termination]\ngenerations = 0\n")
    with pytest.raises(ConfigError, match=r"bad\.toml: \[termination\] generations"):
        load_config(bad)
    bad.write_text("[problem\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(bad)
    with pytest.raises(FileNotFoundError):
        load_config(tmp_path / "absent.toml")


def test_seeds_get_their_own_directories():
    c = config(seeds=[3, 5])
    assert c.seeds == (3, 5)
    assert c.run_dir(5) == Path("/base/out/run/seed-5")
    assert config(output="/abs/place").output == Path("/abs/place")


def test_moead_has_no_duplicate_elimination():
    c = config(algorithm={"name": "moead", "ref_partitions": 4})
    assert c.algorithm.duplicates == "none" and not c.algorithm.reject_evaluated
    with pytest.raises(ConfigError, match="duplicates must be 'none' for moead"):
        config(algorithm={"name": "moead", "duplicates": "key"})


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 10_000), st.sampled_from([("", 1), ("s", 1), ("m", 60), ("h", 3600)]))
def test_durations(n, unit):
    suffix, factor = unit
    assert parse_duration(f"{n}{suffix}") == n * factor
    assert parse_duration(n) == n


def test_bad_durations():
    for value in (0, -3, "3 days", "m"):
        with pytest.raises(ConfigError):
            parse_duration(value)
