"""Büchi automata for tasks: the one place to import them from.

The concepts live in their own modules: ``graphs`` (SCCs, reachability, liveness,
distances), ``buchi`` (the interface every automaton shares and the explicit automaton
with its reductions), ``product`` (the lazy product and its per-group analysis),
``combinators`` (intersection, union, completion) and ``monitor`` (following a run).
``translate`` is the general LTL translator of ``translator``.
"""

from skillweave.coordinator.buchi import Automaton, BuchiAutomaton
from skillweave.coordinator.combinators import complete, intersect, starting_with, union
from skillweave.coordinator.graphs import TooLarge, scc_iter
from skillweave.coordinator.monitor import Monitor
from skillweave.coordinator.product import Product, explicit
from skillweave.coordinator.translator import translate

__all__ = ["Automaton", "BuchiAutomaton", "Product", "Monitor", "TooLarge", "intersect", "union",
           "complete", "starting_with", "explicit", "translate", "scc_iter"]
