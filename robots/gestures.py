"""Temporal filtering of gesture detections; no physics, so the skill layer can use it cheaply."""

from __future__ import annotations


class GestureFilter:
    """Temporal filtering: a gesture counts once seen in ``consecutive`` frames in a row."""

    def __init__(self, consecutive: int = 5, min_confidence: float = 0.3):
        self.consecutive, self.min_confidence = consecutive, min_confidence
        self.label: str | None = None
        self.run = 0
        self.accepted: str | None = None

    def update(self, label: str, confidence: float) -> str | None:
        """Feed one frame's label; returns the accepted gesture once there is one."""
        if label == "none" or confidence < self.min_confidence:
            self.label, self.run = None, 0
        elif label == self.label:
            self.run += 1
        else:
            self.label, self.run = label, 1
        if self.accepted is None and self.run >= self.consecutive:
            self.accepted = self.label
        return self.accepted
