"""Merging elements into classes (union–find), each class named by its least member."""

from __future__ import annotations

from collections.abc import Iterable


def least_members(n: int, pairs: Iterable[tuple[int, int]]) -> list[int]:
    """Return the class of each of ``0 .. n - 1``, as its least member, when the two elements
    of every pair are merged.

    Raises
    ------
    IndexError
        If a pair holds an element outside ``0 .. n - 1``.
    """
    parent = list(range(n))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = x = parent[parent[x]]  # path halving keeps the trees flat
        return x

    pairs = list(pairs)
    for a, b in pairs:
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    # only paired elements ever left their own class: point them straight at their class
    for a, b in pairs:
        parent[a], parent[b] = find(a), find(b)
    return parent
