"""Assigners (Step 4 of the cycle) as plugins; see `base` for the interface.

Built in: `paper` (the default, Sec. III-C's 0-1 program), `greedy`, `hungarian`,
`auction` and `random`; docs/assigners.md compares them.
"""

from cotransport.planner.assigners.base import (
    ASSIGNERS,
    BUILTIN,
    DEFAULT,
    Assigner,
    Slots,
    check_assigner_params,
    make_assigner,
    register_assigner,
    registered_assigners,
)

__all__ = ["ASSIGNERS", "BUILTIN", "DEFAULT", "Assigner", "Slots", "check_assigner_params",
           "make_assigner", "register_assigner", "registered_assigners"]
