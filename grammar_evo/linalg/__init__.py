"""Sparse symmetric linear algebra for geometry and mechanics: bandwidth-reducing orderings,
the structural test for singular systems and one bordered banded Cholesky factorisation."""

from grammar_evo.linalg.cholesky import (
    PIVOT_TOL,
    BandedCholesky,
    BandedPattern,
    SingularMatrixError,
    factorise_elements,
)
from grammar_evo.linalg.connectivity import unheld_part
from grammar_evo.linalg.ordering import (
    BorderedOrder,
    adjacency,
    bandwidth,
    bordered_order,
    dof_order,
    pseudo_peripheral_node,
    rcm_order,
    reverse_cuthill_mckee,
    zigzag_order,
)

__all__ = [
    "PIVOT_TOL",
    "BandedCholesky",
    "BandedPattern",
    "BorderedOrder",
    "SingularMatrixError",
    "adjacency",
    "bandwidth",
    "bordered_order",
    "dof_order",
    "factorise_elements",
    "pseudo_peripheral_node",
    "rcm_order",
    "reverse_cuthill_mckee",
    "unheld_part",
    "zigzag_order",
]
