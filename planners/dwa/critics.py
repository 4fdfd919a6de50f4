"""The DWA's scoring terms as small named critics, and their normalisation (Eqs. 4-7 of the paper).

Each critic maps every sampled (v, ω) trajectory to a raw score (higher is better); normalisation is a
separate step applied over the *admissible* samples only, and the planner adds the weighted normalised
scores:

    G(v, ω) = α·heading + β·dist + γ·velocity              (Eq. 4, traditional DWA, "dwa")
    G(v, ω) = α·heading + β·dist + γ·velocity + δ·DIST     (Eq. 7, improved DWA, "improved-dwa")

(the paper's overall factor σ scales every score alike and cannot change the choice, so it is left out).

- ``heading`` = 180° − |θ_da|, θ_da the angle between the robot's heading at the end of the predicted
  trajectory and the line from that point to the current sub-goal (Eq. 4's text), in degrees, in [0, 180].
- ``dist`` = the clearance of the predicted trajectory: the smallest distance (m) from any of its points to
  a static obstacle boundary or a moving obstacle's disc the robot can see, capped at ``dist_cap``. (The paper
  words it as the distance from the trajectory's end point; the minimum over the trajectory is the issue's
  definition and is never larger, so it is the safe reading.)
- ``velocity`` = v, the linear velocity of the sample.
- ``DIST`` = Eq. 6: ‖p_pred − p_start‖ − ‖p_cur − p_start‖, the path-length progress away from the episode's
  start point made by the predicted trajectory. It is negative for trajectories that come back toward the
  start.

Normalisation (Eq. 5): ``sum`` divides each score by its sum over the admissible set, so each normalised
term sums to 1 there. It needs non-negative scores: heading, dist and velocity are. DIST can be negative, so
it is first made non-negative by a *constant* shift, the largest value |DIST| can take: by the triangle
inequality |DIST| <= ‖p_pred − p_cur‖ <= v_max·predict_time, so DIST + v_max·predict_time lies in
[0, 2·v_max·predict_time] and is then sum-normalised (``bound-sum``). This is the paper's own construction for
heading (180° − |θ_da| is −|θ_da| shifted by its bound, 180°). A data-dependent shift (subtracting the
minimum over the admissible set) would also be well defined, but it stretches DIST's spread to the whole
[0, 2/n] range while the other terms vary by a few per cent around 1/n, so it would silently multiply δ by an
order of magnitude; `shift_sum_normalise` is kept for comparison (see docs/dwa.md). When every admissible
score is 0 the term cannot tell the samples apart and is set to 1/n on each, which still sums to 1 and does
not change the choice.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .window import wrap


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
    dist_cap: float
    dist_bound: float = 0.0  # v_max * predict_time: the constant shift that makes DIST non-negative


def heading(ci: CriticInput) -> np.ndarray:
    """180° − |θ_da| toward the current sub-goal (Eq. 4)."""
    bearing = np.arctan2(ci.target[1] - ci.end_y, ci.target[0] - ci.end_x)
    theta_da = wrap(bearing - ci.end_th)
    return 180.0 - np.abs(np.degrees(theta_da))


def dist(ci: CriticInput) -> np.ndarray:
    """Clearance of the predicted trajectory, capped (Eq. 4)."""
    return np.minimum(ci.clearance, ci.dist_cap)


def velocity(ci: CriticInput) -> np.ndarray:
    """v (Eq. 4)."""
    return np.asarray(ci.v, dtype=np.float64).copy()


def path_progress(ci: CriticInput) -> np.ndarray:
    """DIST = ‖p_pred − p_start‖ − ‖p_cur − p_start‖ (Eq. 6)."""
    sx, sy = ci.start
    return np.hypot(ci.end_x - sx, ci.end_y - sy) - np.hypot(ci.cur[0] - sx, ci.cur[1] - sy)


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
    name: str
    score: Callable[[CriticInput], np.ndarray]
    normalise: Callable[[np.ndarray, np.ndarray, CriticInput], np.ndarray]
    weight_key: str  # the DWAConfig field holding its weight
    equation: str


#: Every critic by name (the names used in DWAConfig.critics).
CRITICS: dict[str, Critic] = {
    "heading": Critic("heading", heading, lambda r, a, ci: sum_normalise(r, a), "alpha", "Eq. 4"),
    "dist": Critic("dist", dist, lambda r, a, ci: sum_normalise(r, a), "beta", "Eq. 4"),
    "velocity": Critic("velocity", velocity, lambda r, a, ci: sum_normalise(r, a), "gamma", "Eq. 4"),
    "DIST": Critic(
        "DIST", path_progress, lambda r, a, ci: bound_sum_normalise(r, a, ci.dist_bound), "delta", "Eq. 6"
    ),
}
