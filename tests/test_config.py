"""Experiment configs: the shipped files validate; every mistake names its key and the allowed
values."""

from pathlib import Path
from types import SimpleNamespace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grammar_evo.config import load_config, parse_config, parse_duration
from grammar_evo.errors import ConfigError
from grammar_evo.memory import check_memory, memory_needs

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


@pytest.mark.parametrize(
    ("sections", "words"),
    [
        (
            {"algorithm": {"name": "ga"}},
            ["[algorithm] name", "nsga2", "nsga3", "smsemoa", "moead", "random", "'ga'"],
        ),
        (
            {"operators": {"crossover": "sbx"}},
            ["[operators] crossover", "uniform", "two_point", "hux", "'sbx'"],
        ),
        ({"operators": {"mutation": "pm"}}, ["[operators] mutation", "bitflip"]),
        ({"operators": {"crosover": "hux"}}, ["[operators]", "'crosover'", "crossover_prob"]),
        ({"operators": {"mutation_prob": 1.5}}, ["[operators] mutation_prob", "[0, 1]"]),
        ({"algorithm": {"pop_size": 1}}, ["[algorithm] pop_size", ">= 2"]),
        ({"algorithm": {"pop_size": True}}, ["[algorithm] pop_size", "int"]),
        ({"algorithm": {"pop_size": "ten"}}, ["[algorithm] pop_size", "int", "'ten'"]),
        ({"algorithm": {"ref_partitions": 3}}, ["ref_partitions", "nsga3, moead", "nsga2"]),
        ({"algorithm": {"name": "moead", "pop_size": 10}}, ["pop_size", "moead"]),
        (
            {"algorithm": {"duplicates": "genome", "reject_evaluated": True}},
            ["reject_evaluated", "'key'"],
        ),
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
    ],
)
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
    bad.write_bytes("# Mod\u00e8le\n[problem]\nname = 'toy'\n".encode("latin-1"))
    with pytest.raises(ConfigError, match=r"bad\.toml: not UTF-8 text \(byte 0xe8"):
        load_config(bad)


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


# every value out of range names its key; NaN and infinities are values out of range
@pytest.mark.parametrize(
    ("sections", "words"),
    [
        (
            {"termination": {"wall_time": float("nan")}},
            ["[termination] wall_time", "finite", "nan"],
        ),
        ({"termination": {"wall_time": float("inf")}}, ["[termination] wall_time", "finite"]),
        ({"termination": {"wall_time": -5}}, ["[termination] wall_time", "positive"]),
        ({"termination": {"wall_time": 10**400}}, ["[termination] wall_time", "finite"]),
        ({"termination": {"wall_time": "9" * 400 + "h"}}, ["[termination] wall_time", "finite"]),
        ({"termination": {"generations": -1}}, ["[termination] generations", ">= 1"]),
        ({"termination": {"unique_evaluations": 0}}, ["[termination] unique_evaluations", ">= 1"]),
        ({"operators": {"crossover_prob": float("nan")}}, ["[operators] crossover_prob", "[0, 1]"]),
        ({"operators": {"mutation_prob": float("-inf")}}, ["[operators] mutation_prob", "[0, 1]"]),
        (
            {"algorithm": {"name": "moead", "prob_neighbor_mating": float("nan")}},
            ["[algorithm] prob_neighbor_mating"],
        ),
        ({"algorithm": {"n_offsprings": 0}}, ["[algorithm] n_offsprings", ">= 1"]),
        ({"algorithm": {"name": "surrogate", "pool": 0}}, ["[algorithm] pool", ">= 1"]),
        ({"algorithm": {"name": "surrogate", "n_initial": -4}}, ["[algorithm] n_initial"]),
        ({"algorithm": {"name": "nsga3", "ref_partitions": 0}}, ["[algorithm] ref_partitions"]),
        ({"seed": -1}, ["top level seed", "[0, 2^63 - 1]", "-1"]),
        ({"seed": 2**63}, ["top level seed", "[0, 2^63 - 1]"]),
        ({"seed": 1.5}, ["top level seed", "int"]),
        ({"seeds": [1, -2]}, ["top level seeds", "-2"]),
        ({"executor": {"workers": 0}}, ["[executor] workers", ">= 1", "got 0"]),
        ({"executor": {"workers": -3}}, ["[executor] workers", ">= 1"]),
        ({"executor": {"kind": "dask", "scheduler": " "}}, ["[executor] scheduler"]),
        ({"output": ""}, ["top level output"]),
        (
            {"problem": {"name": "toy", "params": {"span": float("nan")}}},
            ["[problem] params.span", "finite"],
        ),
        (
            {"problem": {"name": "toy", "params": {"loads": {"z": [1.0, float("inf")]}}}},
            ["[problem] params.loads.z[1]", "finite"],
        ),
    ],
)
def test_values_out_of_range_name_the_key(sections, words):
    with pytest.raises(ConfigError) as err:
        config(**sections)
    for word in words:
        assert word in str(err.value)


def test_the_largest_and_smallest_seeds_are_kept():
    assert config(seed=0).seeds == (0,)
    assert config(seeds=[0, 2**63 - 1]).seeds == (0, 2**63 - 1)


# sizes whose run cannot fit in memory are refused with the estimate; no machine has an EiB
@pytest.mark.parametrize(
    ("sections", "keys"),
    [
        ({"algorithm": {"name": "surrogate", "pool": 10**12}}, "[algorithm] pool = 10"),
        ({"algorithm": {"pop_size": 10**15}}, "[algorithm] pop_size = 10"),
        ({"algorithm": {"n_offsprings": 10**15}}, "n_offsprings = 10"),
        ({"algorithm": {"name": "surrogate", "n_initial": 10**15}}, "[algorithm] n_initial = 10"),
        (
            {"algorithm": {"name": "nsga3", "ref_partitions": 10**17}},
            "[algorithm] ref_partitions = 10",
        ),
        (
            {"algorithm": {"name": "moead", "ref_partitions": 10**17}},
            "[algorithm] ref_partitions = 10",
        ),
        ({"executor": {"workers": 10**9}}, "[executor] workers = 10"),
    ],
)
def test_sizes_that_cannot_fit_in_memory_are_refused(sections, keys):
    with pytest.raises(ConfigError) as err:
        config(**sections)
    message = str(err.value)
    assert keys in message and "GiB" in message and "more than this machine's" in message


def test_memory_estimate_counts_the_problems_genes():
    # 1000 x 100 surrogate candidates: small with one gene, but each of 2000 genes carries a
    # model row of ~2 million float64 terms, 32 MB: far past any machine
    c = config(algorithm={"name": "surrogate", "pool": 1000, "pop_size": 100})
    assert check_memory(c, n_genes=1) < 2**30
    with pytest.raises(ConfigError, match=r"pool = 1000 and pop_size = 100.*of 2000 genes"):
        check_memory(c, n_genes=2000)


def test_memory_estimate_is_bounded_by_the_termination():
    def kept(n_genes=40, **termination):
        c = parse_config(
            {"problem": {"name": "toy"}, "termination": termination, "executor": {"kind": "serial"}}
        )
        return [(n.keys, n.what) for n in memory_needs(c, n_genes) if "kept" in n.what]

    # nsga2 with 20 members and 20 offspring: 20 + 99 x 20 designs in 100 generations
    assert kept(generations=100) == [("[termination] generations = 100", "2000 evaluations kept")]
    # the limit is checked after each generation: one more generation may go past it
    assert kept(generations=100, unique_evaluations=500) == [
        ("[termination] unique_evaluations = 500", "520 evaluations kept")
    ]
    assert kept(n_genes=5, generations=100) == [
        ("[termination] generations = 100", "32 evaluations kept")
    ]
    # a wall time alone bounds nothing the config can count
    assert kept(wall_time=60) == []


@pytest.mark.parametrize(
    ("options", "words"),
    [
        (["--workers", "0"], ["--workers", ">= 1", "got 0"]),
        (["--workers", "-2"], ["--workers", ">= 1"]),
        (["--workers", "1000000000"], ["[executor] workers = 1000000000", "GiB"]),
        (["--seed", "-1"], ["--seed", "[0, 2^63 - 1]"]),
    ],
)
def test_command_line_overrides_are_checked_like_the_file(
    tmp_path, capsys, monkeypatch, options, words
):
    import grammar_evo.search.runner as runner
    from grammar_evo.cli import EXIT_BAD_INPUT, main

    def refuse(*args, **kwargs):
        raise ConfigError("the command line let it through")

    # the command line must refuse it before the runner (which checks memory too) starts
    monkeypatch.setattr(runner, "run_experiment", refuse)
    path = tmp_path / "c.toml"
    path.write_text("[problem]\nname = 'toy'\n[termination]\ngenerations = 1\n")
    assert main(["run", str(path), "--quiet", *options]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    for word in words:
        assert word in err
    assert not (tmp_path / "out").exists()


def test_large_enumerations_need_allow_large():
    from grammar_evo.search.enumeration import run_enumeration

    # the guard looks only at the genome count, before any store or executor is opened
    problem = SimpleNamespace(space=SimpleNamespace(n_genes=25))
    with pytest.raises(ConfigError) as err:
        run_enumeration(config(), problem=problem)
    for word in ("2^25 = 33,554,432 genomes", "2^24", "--allow-large", "allow_large=True"):
        assert word in str(err.value)


@pytest.mark.parametrize(("options", "allowed"), [([], False), (["--allow-large"], True)])
def test_enumerate_passes_allow_large_on(tmp_path, monkeypatch, options, allowed):
    import grammar_evo.search.enumeration as enumeration
    from grammar_evo.cli import EXIT_BAD_INPUT, main

    seen = {}

    def refuse(config, **kwargs):
        seen.update(kwargs)
        raise ConfigError("stop here")

    monkeypatch.setattr(enumeration, "run_enumeration", refuse)
    path = tmp_path / "c.toml"
    path.write_text("[problem]\nname = 'toy'\n[termination]\ngenerations = 1\n")
    assert main(["enumerate", str(path), "--quiet", *options]) == EXIT_BAD_INPUT
    assert seen["allow_large"] is allowed


def test_a_search_checks_memory_with_its_problems_genes(tmp_path):
    from grammar_evo.search.runner import run_search

    c = config(
        algorithm={"name": "surrogate", "pool": 1000, "pop_size": 100}, output=str(tmp_path / "out")
    )
    problem = SimpleNamespace(space=SimpleNamespace(n_genes=2000), objectives=("a", "b"))
    with pytest.raises(ConfigError, match="of 2000 genes"):
        run_search(c, problem=problem, executor=SimpleNamespace(close=lambda: None))
    assert not (tmp_path / "out").exists()
