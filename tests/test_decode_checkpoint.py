"""An enumeration's decoding resumes where it stopped (#17.1): the checkpoint file holds every
whole batch, a batch cut short is decoded again, and nothing else is."""

import pickle

import pytest

from grammar_evo.config import parse_config
from grammar_evo.design.space import DesignSpace
from grammar_evo.errors import ConfigError
from grammar_evo.mesh.primitives import grid
from grammar_evo.search.decoding import decode_all
from grammar_evo.search.enumeration import DECODED, ENUMERATION_DIR, run_enumeration
from grammar_evo.search.executors import SerialExecutor

# 4 x 4 grid: 8 strips, one gene each, 256 genomes; chunks of one genome make batches of 64
SPACE = DesignSpace(grid(4, 4), tuple((s,) for s in range(8)))
CHUNK = 1
BATCH = 64


class Counting(SerialExecutor):
    """A serial executor that counts the genomes it is given and can stop after some batches."""

    def __init__(self, stop_after: int | None = None):
        self.genomes = 0
        self.batches = 0
        self.stop_after = stop_after

    def _do(self, fn, items):
        if self.stop_after is not None and self.batches == self.stop_after:
            raise KeyboardInterrupt("stopped")
        self.batches += 1
        self.genomes += sum(len(chunk) for chunk in items)
        yield from super()._do(fn, items)


def summary(found):
    return (
        {k: sorted(v) for k, v in found.genomes.items()},
        dict(found.invalid),
        found.topology,
    )


@pytest.fixture(scope="module")
def plain():
    return summary(decode_all(SPACE, chunk_size=CHUNK))


def test_a_checkpointed_decoding_is_the_plain_one(tmp_path, plain):
    path = tmp_path / "decoded"
    assert summary(decode_all(SPACE, chunk_size=CHUNK, checkpoint=path)) == plain
    # a second call finds every genome decoded and decodes none
    again = Counting()
    assert summary(decode_all(SPACE, again, chunk_size=CHUNK, checkpoint=path)) == plain
    assert again.genomes == 0


@pytest.mark.parametrize("cut", ["none", "its end", "a key"])
def test_an_interrupted_decoding_resumes_after_its_last_whole_batch(tmp_path, plain, cut):
    path = tmp_path / "decoded"
    with pytest.raises(KeyboardInterrupt):
        decode_all(SPACE, Counting(stop_after=2), chunk_size=CHUNK, checkpoint=path)
    # a third frame cut short, as a kill while writing it leaves it: by its last byte, or
    # within a long key (which, left in the file, would swallow the frames written after it)
    frame = pickle.dumps((3 * BATCH, [(b"k" * 100_000, b"t")], [(128, 0, None, 4)]))
    with open(path, "ab") as f:
        f.write({"none": b"", "its end": frame[:-1], "a key": frame[: len(frame) // 2]}[cut])
    resumed = Counting()
    assert summary(decode_all(SPACE, resumed, chunk_size=CHUNK, checkpoint=path)) == plain
    assert resumed.genomes == 256 - 2 * BATCH
    # the frame cut short is gone from the file: the frames after it are read back
    again = Counting()
    assert summary(decode_all(SPACE, again, chunk_size=CHUNK, checkpoint=path)) == plain
    assert again.genomes == 0


def test_the_checkpoint_of_another_space_is_refused(tmp_path):
    path = tmp_path / "decoded"
    decode_all(DesignSpace(grid(3, 2), tuple((s,) for s in range(5))), checkpoint=path)
    with pytest.raises(ConfigError, match="decoded.*another design space"):
        decode_all(SPACE, chunk_size=CHUNK, checkpoint=path)
    path.write_bytes(b"not a pickle")
    with pytest.raises(ConfigError, match="no decode checkpoint"):
        decode_all(SPACE, chunk_size=CHUNK, checkpoint=path)


@pytest.mark.slow
def test_a_new_enumeration_ignores_a_stale_checkpoint_and_removes_it_when_done(tmp_path):
    config = parse_config(
        {
            "problem": {"name": "toy"},
            "output": str(tmp_path),
            "executor": {"kind": "serial"},
            "termination": {"generations": 1},
        }
    )
    stale = tmp_path / ENUMERATION_DIR / DECODED
    stale.parent.mkdir(parents=True)
    stale.write_bytes(b"left by a store that is gone")
    result = run_enumeration(config)
    assert (result.genomes, result.designs) == (1024, 4)  # as run_enumeration's example
    assert not stale.exists()
