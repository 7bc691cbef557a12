"""Policy layer: skill MDPs, planning, evaluation, policy cache, executor (``skillweave.policy``)."""
