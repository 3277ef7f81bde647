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
    for a, b in pairs:
        if not (0 <= a < n and 0 <= b < n):
            raise IndexError(f"pair ({a}, {b}) holds an element outside 0 .. {n - 1}")
        # inlined finds with path halving: the rules call this in their inner loops
        while parent[a] != a:
            parent[a] = a = parent[parent[a]]
        while parent[b] != b:
            parent[b] = b = parent[parent[b]]
        if a < b:
            parent[b] = a
        elif b < a:
            parent[a] = b
    # a class only ever points at a smaller one, so parent[v] <= v: in increasing order, each
    # element's parent already names its class when the element is reached
    for v in range(n):
        parent[v] = parent[parent[v]]
    return parent
