"""Skill layer, part 2: containers, YAML behaviours and the runner (``skillweave.behaviors``)."""
