"""heading = 180° − |θ_da| toward the current sub-goal (Eq. 4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..window import wrap
from .base import Critic, CriticInput


def heading(ci: CriticInput) -> np.ndarray:
    """180° − |θ_da|: θ_da the angle between the heading at the end of the prediction and the line from
    that point to the sub-goal, in degrees, in [0, 180]."""
    bearing = np.arctan2(ci.target[1] - ci.end_y, ci.target[0] - ci.end_x)
    theta_da = wrap(bearing - ci.end_th)
    return 180.0 - np.abs(np.degrees(theta_da))


@dataclass(frozen=True)
class Heading(Critic):
    name = "heading"
    weight_key = "alpha"
    equation = "Eq. 4"

    def score(self, ci: CriticInput) -> np.ndarray:
        return heading(ci)
