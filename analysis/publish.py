"""Writing report files into a folder the user may also keep files in, never over theirs.

A report is written whole into a fresh staging folder inside its destination
(:func:`staged`), then moved into place file by file (:func:`publish`). A file already at a
destination path is replaced only if a report wrote it there and nobody changed it since:
each folder's ``.grammar_evo_files.json`` (the manifest) lists the files reports wrote into it
with their SHA-256. Anything else there (a user's ``report.md`` or ``designs.csv``, or one of
ours they edited) makes the whole report refuse before any file moves, naming that file.

Refusing was chosen over writing into a subfolder of its own: the report's files keep the
names and places the README, the CLI and the comparison describe, and the rule "never over a
file a report did not write" holds in any folder, a subfolder included.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from grammar_evo.errors import ConfigError

MANIFEST = ".grammar_evo_files.json"


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _manifest(out: Path) -> dict[str, list[str]]:
    """The files reports wrote into ``out``: name → the hashes they may have (an unreadable
    manifest lists nothing, so that nothing is overwritten on its word)."""
    try:
        data = json.loads((out / MANIFEST).read_text())
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict):
        return {}
    return {str(k): [str(h) for h in v] for k, v in data.items() if isinstance(v, list)}


def _write_manifest(out: Path, entries: dict[str, list[str]]) -> None:
    tmp = out / f"{MANIFEST}.tmp"
    tmp.write_text(json.dumps(dict(sorted(entries.items())), indent=1) + "\n")
    os.replace(tmp, out / MANIFEST)


@contextmanager
def _folder_lock(out: Path) -> Iterator[None]:
    """Hold an exclusive flock on the folder itself while its files and manifest change, so
    that two reports written at once do not interleave."""
    fd = os.open(out, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def publish(staging: Path, out: Path) -> list[Path]:
    """Move every file of ``staging`` to the same place under ``out``; return their new paths.

    Raises
    ------
    ConfigError
        Naming the first destination that holds a file no report wrote (or one changed
        since); then nothing has moved.
    """
    files = sorted(p for p in staging.rglob("*") if p.is_file() and p.name != MANIFEST)
    names = [p.relative_to(staging).as_posix() for p in files]
    with _folder_lock(out):
        written = _manifest(out)
        for name in names:
            target = out / name
            if not (target.exists() or target.is_symlink()):
                continue
            if (
                target.is_symlink()
                or not target.is_file()
                or _sha256(target) not in written.get(name, ())
            ):
                raise ConfigError(
                    f"{target} exists and no grammar_evo report wrote it (or it was changed "
                    "since): the report will not overwrite it; move it away and write the "
                    "report again (grammar-evo report), or give the run another output "
                    "directory ([output] or --output)"
                )
        hashes = {name: _sha256(p) for name, p in zip(names, files, strict=True)}
        # listed before the move, with the old hashes kept until it is done, so that a kill
        # in between leaves every file either listed or untouched
        _write_manifest(
            out, {**written, **{n: sorted({*written.get(n, ()), h}) for n, h in hashes.items()}}
        )
        for name, p in zip(names, files, strict=True):
            (out / name).parent.mkdir(parents=True, exist_ok=True)
            os.replace(p, out / name)
        _write_manifest(out, {**written, **{n: [h] for n, h in hashes.items()}})
    return [out / name for name in names]


@contextmanager
def staged(out_dir: str | Path) -> Iterator[Path]:
    """A fresh folder inside ``out_dir`` (created if needed) to write files into; leaving the
    block without an error publishes them into ``out_dir`` (:func:`publish`). The folder is
    removed in any case.

    Raises
    ------
    ConfigError
        If ``out_dir`` cannot be created or written, or as :func:`publish`.
    """
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".report-", dir=out))
    except OSError as err:
        raise ConfigError(f"cannot write the report into {out}: {err.strerror or err}") from err
    try:
        yield tmp
        publish(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
