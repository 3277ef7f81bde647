"""Design identifiers: short stable names of design keys, for tables, figures and files."""

from __future__ import annotations

import hashlib


def design_id(key: bytes) -> str:
    """A short stable identifier of a design key (for tables and figures).

    Examples
    --------
    >>> a, b = ge.canonical_key(ge.grid(3, 2)), ge.canonical_key(ge.grid(2, 3))
    >>> ge.design_id(a) == ge.design_id(b), len(ge.design_id(a))
    (True, 12)
    """
    return hashlib.blake2b(key, digest_size=6).hexdigest()
