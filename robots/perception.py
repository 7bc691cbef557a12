"""Perception: region scans with a base's laser scanner, gesture recognition at a station.

Region scan (paper section 4.1): a fan of rays (pybullet ``rayTestBatch``) from the
scanner over a station's scan area, which is normally empty; the hits that land inside
the area are detections. A perception state averages the count over repeated scans.

Gestures (paper section 3.1.3): a camera sees the worker's shoulder, elbow and hand
(pybullet bodies) with Gaussian noise and sometimes not at all. A frame's pose is
compared, by Euclidean distance, with the templates of a resting and a pointing arm;
a pointing arm's direction selects the supply indicator it points at. ``GestureFilter``
accepts a gesture only once it was seen in several consecutive frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from skillweave.robots.physics import pb

from skillweave.robots.gestures import GestureFilter  # noqa: F401  (re-exported)
from skillweave.robots.worker import FOREARM, UPPER_ARM


class RegionScanner:
    """The laser scanner of a mobile base, used to look at a station's scan area."""

    DURATIONS = ()

    def __init__(self, world, base, rays: int = 48, dropout: float = 0.05, noise: float = 0.02,
                 height: float = 0.25):
        self.world, self.base = world, base
        self.rays, self.dropout, self.noise, self.height = rays, dropout, noise, height
        self.rng = world.rng("scanner/" + base.name)
        self.station: str | None = None
        self.missed = False
        self._rays: tuple = (None, None)   # where from, and the fan of rays from there

    def start(self, station: str) -> None:
        """Begin an observation of a station; a ``missed_detection`` fault blinds all of it."""
        region = self.world.regions.get(station)
        if region is None or region.scan is None:
            raise ValueError(f"station '{station}' has no scan area")
        self.station = station
        self.missed = self.world.faults.should_fail(self.base.name, "missed_detection")

    def scan(self) -> int:
        """One sweep over the scan area of the started station: the number of hits inside it."""
        (cx, cy), (w, h) = self.world.regions[self.station].scan
        x, y = self.base.position
        fan, reach, starts, ends = self._fan(self.station, x, y)
        results = pb.rayTestBatch(starts, ends, physicsClientId=self.world.physics)
        if self.missed:
            return 0
        hits = 0
        for (body, _, fraction, _, _), angle in zip(results, fan):
            if body < 0 or self.rng.random() < self.dropout:
                continue
            r = fraction * reach + self.rng.normal(0.0, self.noise)
            px, py = x + r * math.cos(angle), y + r * math.sin(angle)
            if abs(px - cx) <= w / 2 and abs(py - cy) <= h / 2:
                hits += 1
        return hits

    def _fan(self, station: str, x: float, y: float) -> tuple[list, float, list, list]:
        """The rays' angles, length, starts and ends from ``(x, y)`` over the station's area:
        the same for every scan of one observation (the base stands still), so made once."""
        key = (station, x, y, self.rays, self.height)
        if self._rays[0] != key:
            (cx, cy), (w, h) = self.world.regions[station].scan
            corners = [(cx + sx * w / 2, cy + sy * h / 2) for sx in (-1, 1) for sy in (-1, 1)]
            angles = np.array([math.atan2(py - y, px - x) for px, py in corners])
            centre = math.atan2(cy - y, cx - x)
            offsets = (angles - centre + math.pi) % (2 * math.pi) - math.pi
            reach = max(math.hypot(px - x, py - y) for px, py in corners) + 0.5
            fan = (centre + np.linspace(offsets.min() - 0.05, offsets.max() + 0.05, self.rays)).tolist()
            starts = [(x, y, self.height)] * self.rays
            ends = [(x + reach * math.cos(a), y + reach * math.sin(a), self.height) for a in fan]
            self._rays = (key, (fan, reach, starts, ends))
        return self._rays[1]


@dataclass(frozen=True)
class Frame:
    """What the camera saw: its confidence of seeing a person and their arm keypoints."""

    human: float
    keypoints: np.ndarray | None     # (3, 3): shoulder, elbow, hand


class GestureCamera:
    """The RGB-D camera of an assembly station, watching the station's worker."""

    DURATIONS = ()

    def __init__(self, world, station: str, noise: float = 0.03, dropout: float = 0.05, robot: str = "",
                 template_sigma: float = 0.2, max_distance: float = 0.35, max_angle: float = 0.35):
        region = world.regions.get(station)
        if region is None or region.worker is None or not region.indicators:
            raise ValueError(f"station '{station}' has no worker or no supply indicators in the map")
        self.world, self.station = world, station
        self.worker = world.workers[station]
        self.noise, self.dropout = noise, dropout
        self.template_sigma, self.max_distance, self.max_angle = template_sigma, max_distance, max_angle
        self.rng = world.rng("camera/" + station)
        self.missed = False
        self.robot = robot or station
        shoulder = np.array(self.worker.shoulder)
        self._indicators = {}
        for supply, _ in region.indicators:
            pos, _ = pb.getBasePositionAndOrientation(world.indicator(station, supply),
                                                      physicsClientId=world.physics)
            d = np.array(pos) - shoulder
            self._indicators[supply] = d / np.linalg.norm(d)
        pitch = float(np.mean([math.asin(d[2]) for d in self._indicators.values()]))
        ray = np.array([math.cos(pitch), 0.0, math.sin(pitch)])
        self.templates = {
            "point": np.concatenate([UPPER_ARM * ray, (UPPER_ARM + FOREARM) * ray]),
            "rest": np.array([0.0, 0.0, -UPPER_ARM, 0.0, 0.0, -(UPPER_ARM + FOREARM)]),
        }

    def start(self) -> None:
        """Begin an observation; a ``missed_detection`` fault hides the worker for all of it."""
        self.missed = self.world.faults.should_fail(self.robot, "missed_detection")

    def frame(self) -> Frame:
        if self.missed or self.rng.random() < self.dropout:
            return Frame(float(self.rng.uniform(0.0, 0.3)), None)
        truth = np.array([pb.getBasePositionAndOrientation(b, physicsClientId=self.world.physics)[0]
                          for b in self.worker.bodies])
        return Frame(float(self.rng.uniform(0.7, 1.0)), truth + self.rng.normal(0.0, self.noise, truth.shape))

    def classify(self, frame: Frame) -> tuple[str, float]:
        """``(label, confidence)`` of one frame; labels: a supply name (pointing at it), rest, none."""
        if frame.keypoints is None or frame.human < 0.5:
            return "none", 0.0
        shoulder, elbow, hand = frame.keypoints
        arm = np.concatenate([elbow - shoulder, hand - shoulder])
        yaw = math.atan2(arm[4], arm[3])            # turn the arm so that the hand lies ahead (+x)
        c, s = math.cos(-yaw), math.sin(-yaw)
        turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        pose = np.concatenate([turn @ arm[:3], turn @ arm[3:]])
        distances = {name: float(np.linalg.norm(pose - t)) for name, t in self.templates.items()}
        gesture = min(distances, key=distances.get)
        if distances[gesture] > self.max_distance:
            return "none", 0.0
        confidence = frame.human * math.exp(-distances[gesture] ** 2 / (2 * self.template_sigma ** 2))
        if gesture == "rest":
            return "rest", confidence
        direction = (hand - shoulder) / np.linalg.norm(hand - shoulder)
        angles = {k: math.acos(max(-1.0, min(1.0, float(direction @ d)))) for k, d in self._indicators.items()}
        supply = min(angles, key=angles.get)
        if angles[supply] > self.max_angle:
            return "none", 0.0
        return supply, confidence
