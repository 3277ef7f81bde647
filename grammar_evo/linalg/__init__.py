"""Sparse symmetric linear algebra for geometry and mechanics: bandwidth-reducing orderings and
a banded Cholesky factorisation."""
