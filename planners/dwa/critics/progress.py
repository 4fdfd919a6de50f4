"""DIST = ‖p_pred − p_start‖ − ‖p_cur − p_start‖ (Eq. 6), normalised after a constant shift by its bound."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .base import Critic, CriticInput, bound_sum_normalise


def path_progress(ci: CriticInput) -> np.ndarray:
    """DIST of Eq. 6: the path-length progress away from the episode's start point (negative coming back)."""
    sx, sy = ci.start
    return np.hypot(ci.end_x - sx, ci.end_y - sy) - np.hypot(ci.cur[0] - sx, ci.cur[1] - sy)


@dataclass(frozen=True)
class Progress(Critic):
    name = "DIST"
    weight_key = "delta"
    equation = "Eq. 6"
    bound: float = 0.0  # v_max * predict_time (metres): |DIST| never exceeds it, so DIST + bound >= 0

    @classmethod
    def params(cls, config: Any, robot: Any, n_pred: int) -> dict[str, Any]:
        return {"bound": robot.v_max * n_pred * config.dt}

    def score(self, ci: CriticInput) -> np.ndarray:
        return path_progress(ci)

    def normalise(self, raw: np.ndarray, admissible: np.ndarray) -> np.ndarray:
        return bound_sum_normalise(raw, admissible, self.bound)
