"""The shell: command line, scenarios, the simulation loop, reports, plots, recovery tests and the monitor.

It is the only part of the project that imports the task layer (``skillweave.coordinator``);
the foundation beside it (``skillweave.clock``, ``events``, ``userfiles``, ``durable``, ``memo``)
imports no layer and every layer may use it (DESIGN.md §1).
"""
