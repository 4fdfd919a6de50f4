"""velocity = v, the sample's linear velocity (Eq. 4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Critic, CriticInput


@dataclass(frozen=True)
class Velocity(Critic):
    name = "velocity"
    weight_key = "gamma"
    equation = "Eq. 4"

    def score(self, ci: CriticInput) -> np.ndarray:
        return np.asarray(ci.v, dtype=np.float64).copy()
