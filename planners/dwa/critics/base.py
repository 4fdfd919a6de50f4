"""The critic base class, its input, and the normalisations of Eq. 5 (see `planners.dwa.critics`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np


@dataclass(frozen=True)
class CriticInput:
    """What the critics see for the n samples of one control step (metres, radians, m/s)."""

    v: np.ndarray  # [n] sampled linear velocities
    w: np.ndarray  # [n] sampled angular velocities
    end_x: np.ndarray  # [n] predicted pose at the end of the prediction horizon
    end_y: np.ndarray
    end_th: np.ndarray
    clearance: np.ndarray  # [n] smallest clearance along the predicted trajectory, metres
    cur: tuple[float, float]  # the robot's position now
    start: tuple[float, float]  # the episode's start point (Eq. 6)
    target: tuple[float, float]  # the current sub-goal


def sum_normalise(raw: np.ndarray, admissible: np.ndarray) -> np.ndarray:
    """Eq. 5: raw / Σ_admissible raw; 1/n when the sum is 0; 0 on inadmissible samples. Needs raw >= 0."""
    out = np.zeros(raw.shape, dtype=np.float64)
    n = int(admissible.sum())
    if n == 0:
        return out
    r = raw[admissible]
    if (r < 0).any():
        raise ValueError("sum-normalisation needs non-negative scores; use shift-sum")
    total = float(r.sum())
    out[admissible] = r / total if total > 0 else 1.0 / n
    return out


def bound_sum_normalise(raw: np.ndarray, admissible: np.ndarray, bound: float) -> np.ndarray:
    """Shift by the constant `bound` (>= max |raw|), then Eq. 5: for DIST."""
    return sum_normalise(np.where(admissible, np.maximum(raw + bound, 0.0), 0.0), admissible)


def shift_sum_normalise(raw: np.ndarray, admissible: np.ndarray) -> np.ndarray:
    """Subtract the admissible minimum, then Eq. 5 (for scores that can be negative, like DIST)."""
    if not admissible.any():
        return np.zeros(raw.shape, dtype=np.float64)
    shifted = raw - float(raw[admissible].min())
    return sum_normalise(np.where(admissible, shifted, 0.0), admissible)


@dataclass(frozen=True)
class Critic:
    """One scoring term: a name, its weight (the scale of its normalised score in the sum), its own
    parameters (dataclass fields of the subclass) and its normalisation. `score` maps every sample to a raw
    score (higher is better), vectorised over the samples; `normalise` maps the raw scores to normalised ones
    over the admissible set (default: Eq. 5's sum-normalisation, which needs non-negative raw scores).

    Class attributes: ``name`` (as listed in ``DWAConfig.critics``), ``weight_key`` (the DWAConfig field that
    holds the weight: its user-facing, paper's name), ``equation`` (where it is defined)."""

    name: ClassVar[str]
    weight_key: ClassVar[str]
    equation: ClassVar[str]
    weight: float = 1.0

    @classmethod
    def params(cls, config: Any, robot: Any, n_pred: int) -> dict[str, Any]:
        """The critic's own parameters (its fields besides the weight) from a DWAConfig and RobotLimits;
        `n_pred` is the number of prediction steps. Subclasses with parameters override this."""
        return {}

    def score(self, ci: CriticInput) -> np.ndarray:
        raise NotImplementedError

    def normalise(self, raw: np.ndarray, admissible: np.ndarray) -> np.ndarray:
        return sum_normalise(raw, admissible)
