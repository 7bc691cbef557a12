"""Perception states: a region scan with the base's scanner, a gesture check with a station's camera."""

from __future__ import annotations

from skillweave.events import LOG
from skillweave.robots.gestures import GestureFilter
from skillweave.states.base import ParameterError, State, register


@register("perception.region_scan")
class RegionScan(State):
    """Scan a station's area ``scans`` times, ``interval`` seconds apart, and average the hits:
    ``ready`` at or above ``threshold``, else ``busy``; ``failed`` away from the station.

    Writes the average to userdata ``detections``."""

    outcomes = ("ready", "busy", "failed")
    output_keys = ("detections",)

    def __init__(self, station: str, scans: int = 10, interval: float = 0.5, threshold: float = 3.0):
        if scans < 1:
            raise ParameterError("scans", "needs at least one scan")
        if interval < 0:
            raise ParameterError("interval", "must not be negative")
        if threshold <= 0:
            raise ParameterError("threshold", "must be positive")
        self.station, self.scans, self.interval, self.threshold = station, scans, float(interval), float(threshold)
        self._hits: list[int] = []
        self._next = 0.0
        self._refused: str | None = None

    def on_enter(self, userdata) -> None:
        self._hits, self._next, self._refused = [], self.context.clock.now(), None
        base = self.context.resources["base"]
        if base.region != self.station:
            self._refused = f"cannot scan {self.station} from {base.region or 'outside any region'}"
            return
        self.feedback(f"scanning {self.station} ({self.scans} scans)")
        try:
            self.context.resources["scanner"].start(self.station)
        except ValueError as exc:
            self._refused = str(exc)

    def execute(self, userdata) -> str | None:
        if self._refused is not None:
            self.context.emit(LOG, level="warning", message=self._refused)
            return "failed"
        now = self.context.clock.now()
        if now < self._next - 1e-9:
            return None
        self._hits.append(self.context.resources["scanner"].scan())
        self._next = now + self.interval
        if len(self._hits) < self.scans:
            return None
        average = sum(self._hits) / len(self._hits)
        userdata["detections"] = average
        return "ready" if average >= self.threshold else "busy"


@register("perception.gesture")
class Gesture(State):
    """Watch the station's worker for ``frames`` camera frames.

    A pointing gesture held for ``consecutive`` frames ends it with ``need_<supply>``
    for the indicator pointed at. Otherwise, ``no_need`` if the worker was seen in at
    least ``min_seen`` of the frames, else ``unknown`` (the need stays unknown).
    """

    output_keys = ("gesture_confidence",)

    def __init__(self, station: str, supplies: list[str] = ("s1", "s2"), frames: int = 20,
                 consecutive: int = 5, min_seen: float = 0.5, min_confidence: float = 0.3):
        if not supplies:
            raise ParameterError("supplies", "needs at least one supply")
        if not 1 <= consecutive <= frames:
            raise ParameterError("consecutive", f"must be between 1 and frames ({frames})")
        if not 0 <= min_seen <= 1:
            raise ParameterError("min_seen", "is a fraction between 0 and 1")
        self.station, self.supplies = station, tuple(supplies)
        self.frames, self.consecutive, self.min_seen, self.min_confidence = frames, consecutive, min_seen, min_confidence
        self.outcomes = tuple(f"need_{s}" for s in self.supplies) + ("no_need", "unknown", "failed")
        self._filter = GestureFilter(consecutive, min_confidence)
        self._count = self._seen = 0
        self._confidence = 0.0
        self._refused: str | None = None

    def on_enter(self, userdata) -> None:
        self._filter = GestureFilter(self.consecutive, self.min_confidence)
        self._count = self._seen = 0
        self._confidence = 0.0
        camera = self.context.resources["camera"]
        self._refused = None if camera.station == self.station else (
            f"this camera watches {camera.station}, not {self.station}")
        self.feedback(f"watching the worker at {self.station}")
        camera.start()

    def execute(self, userdata) -> str | None:
        if self._refused is not None:
            self.context.emit(LOG, level="warning", message=self._refused)
            return "failed"
        camera = self.context.resources["camera"]
        frame = camera.frame()
        label, confidence = camera.classify(frame)
        self._count += 1
        self._seen += frame.keypoints is not None and frame.human >= 0.5
        accepted = self._filter.update(label, confidence)
        if label == self._filter.label:
            self._confidence = max(self._confidence, confidence)
        if accepted in self.supplies:
            userdata["gesture_confidence"] = self._confidence
            return f"need_{accepted}"
        if self._count < self.frames:
            return None
        userdata["gesture_confidence"] = self._seen / self._count
        return "no_need" if self._seen >= self.min_seen * self._count else "unknown"
