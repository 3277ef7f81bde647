"""The two-rule strip grammar (Oval et al., section 2.1): strip deletion with collateral
deletions, strip addition along a polyedge, polyedge tracking through rules, density
reduction, and rule sequences that can be replayed."""

from grammar_evo.grammar.addition import Addition, add_strip
from grammar_evo.grammar.deletion import Deletion, delete_strips
from grammar_evo.grammar.density import density_strips, is_density_deletion, reduce_density
from grammar_evo.grammar.rules import AddStrip, AddStrips, DeleteStrip, apply_rules
from grammar_evo.grammar.tracking import StripAdditions, add_strips, update_polyedge

__all__ = [
    "AddStrip",
    "AddStrips",
    "Addition",
    "DeleteStrip",
    "Deletion",
    "StripAdditions",
    "add_strip",
    "add_strips",
    "apply_rules",
    "delete_strips",
    "density_strips",
    "is_density_deletion",
    "reduce_density",
    "update_polyedge",
]
