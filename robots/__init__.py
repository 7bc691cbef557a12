"""Components: the simulated factory and the robots' capabilities (``skillweave.robots``)."""
