"""Skill layer, part 1: states with outcomes (``skillweave.states``)."""
