"""Plan shortening: two moves of one limb in a row become one move.

A greedy best-first search ends with the first chain of stances that reaches the goal, and
that chain often moves a limb twice in a row, the other limbs standing still: from a to b
(a hold that let the search progress), then from b to c (a better one seen from there). Both
moves pass through the same stance σ − L (the limb in the air), so the limb can swing from a to
c at once: from the configuration where it let go of a to the one where it touched down on c,
in σ − L, with the search's own swing planner (:meth:`planner.StancePlanner._swing`: every
state checked as the search checks it). Each merge saves two stance changes; when the new
swing fails the two moves stay. A free limb placed on b and then moved on to c is placed on c.

The end configurations do not change, so neither does anything before or after the merged
moves: the configuration where the limb touches down on c was sampled with the CM inside the
region of σ − L, which is what the new swing needs at its end.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .search import StancePlanner, _Node


def _move(parent: _Node, node: _Node) -> tuple[str, int | None, int] | None:
    """(limb, hold it left or ``None`` from the air, hold it went to) when ``node``'s stance is
    ``parent``'s with one limb moved or placed, else ``None``."""
    before, after = parent.contacts, node.contacts
    if set(before) - set(after):
        return None
    changed = [limb for limb in after if before.get(limb) != after[limb]]
    if len(changed) != 1:
        return None
    limb = changed[0]
    return limb, before.get(limb), after[limb]


def merge_consecutive_moves(planner: StancePlanner, chain: list[_Node], deadline: float
                            ) -> list[_Node]:
    """``chain`` (start first) with each run of moves of one limb merged where a direct swing
    is found (see the module docstring); ``planner.stats.moves_merged`` counts the merges."""

    out = [chain[0]]
    for node in chain[1:]:
        merged = None
        if len(out) >= 2:
            first, parent = out[-1], out[-2]
            one, two = _move(parent, first), _move(first, node)
            if (one is not None and two is not None and one[0] == two[0]
                    and two[1] is not None and one[1] != two[2] and len(node.steps) == 2):
                merged = _merge(planner, parent, first, node, one[0], one[1], deadline)
        if merged is None:
            out.append(node)
        else:
            out[-1] = merged
    return out


def _merge(planner: StancePlanner, parent: _Node, first: _Node, second: _Node, limb: str,
           off: int | None, deadline: float) -> _Node | None:
    """One node for ``first`` (``limb`` from ``off`` to b) and ``second`` (b to c), or
    ``None`` when the swing from ``off`` to c is not found."""
    from .search import _Node

    rest = {k: v for k, v in parent.contacts.items() if k != limb}
    hold = second.contacts[limb]
    steps: list[Any]
    if off is None:  # a free limb's placement: one step in ``rest`` from the parent
        if len(first.steps) != 1:
            return None
        steps, x_from = [], parent.x
    else:
        if len(first.steps) != 2:
            return None
        steps, x_from = [first.steps[0]], first.steps[1][1][0]  # where it let go of ``off``
    holds = [hold] if off is None else [off, hold]
    t0 = time.perf_counter()
    planner.stats.merges_tried += 1
    with planner.validity(rest).swinging(limb, holds):
        path = planner._swing(rest, limb, off, hold, x_from, second.x, deadline)
    planner.stats.time_merging += time.perf_counter() - t0
    if path is None:
        return None
    planner.stats.moves_merged += 1
    return _Node(dict(second.contacts), second.x, second.g - 2, parent, steps + [(rest, path)])
