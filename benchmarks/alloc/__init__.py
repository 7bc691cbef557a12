"""Allocation baselines (issue 7): one model-level team simulation, three allocators.

`team` holds the instance (Experiment I: TIAGo skill MDPs with travel times from the
shipped map, the task automaton, the stations' priors) and the discrete-event
simulation every allocator is judged in; `greedy`, `joint` (the centralized optimum)
and `auctioneer` (the project's own auctions) decide who does what.
"""
