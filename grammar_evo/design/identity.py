"""Design identifiers: short stable names of design keys, for tables, figures and files."""

from __future__ import annotations

import hashlib


def design_id(key: bytes) -> str:
    """A short stable identifier of a design key (for tables and figures)."""
    return hashlib.blake2b(key, digest_size=6).hexdigest()
