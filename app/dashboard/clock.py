"""Playback time shared by the Playback and Crossing tabs: a pure `Clock`, the animation rate, and the sample
at a time."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Frames per second of the playback and crossing animations.
FPS = 30.0


@dataclass
class Clock:
    """Playback time: `advance(wall_dt)` moves it by ``wall_dt * speed`` while playing, and stops at the end."""

    duration: float = 0.0
    t: float = 0.0
    playing: bool = False
    speed: float = 1.0

    def advance(self, wall_dt: float) -> None:
        if self.playing:
            self.t = min(self.duration, self.t + wall_dt * self.speed)
            if self.t >= self.duration:
                self.playing = False

    def play(self) -> None:
        if self.t >= self.duration:
            self.t = 0.0
        self.playing = self.duration > 0

    def pause(self) -> None:
        self.playing = False

    def step(self, dt: float) -> None:
        self.playing = False
        self.t = min(self.duration, max(0.0, self.t + dt))

    def seek(self, t: float) -> None:
        self.t = min(self.duration, max(0.0, float(t))) if math.isfinite(t) else self.t


def sample_index(times: np.ndarray, t: float) -> int:
    """Index of the last sample at or before time t (0 before the first, the last after the end)."""
    i = int(np.searchsorted(times, t, side="right")) - 1
    return min(max(i, 0), len(times) - 1)
