"""Path smoothing of the improved A* (section 2.2.4 of the paper), plus two optional refinements.

1. Key-point extraction (Fig. 3): keep the start, every turning point and the goal; drop the intermediate
   points of straight runs.
2. Redundant-point removal by line of sight (Fig. 4): from the current anchor, skip ahead to the farthest
   following key point that is visible; that point becomes the next anchor; repeat to the goal.
3. (beyond the paper, `optimal_prune`) the same visibility test, but choosing the *shortest* chain of key
   points (a shortest path over the visibility graph of the key points, O(k²) tests) instead of the greedy
   farthest-first chain, which can be longer.
4. (beyond the paper, `refine_passes`) each interior vertex slides, within the cells around it, to the point
   that most shortens its two segments while both stay visible — this moves the path off cell centres,
   towards the taut any-angle path.

Every step only ever replaces a sub-path by a visible shortcut, so smoothing never lengthens a path and never
adds a collision (both are property-tested).
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import los_clear, los_exact

#: Above this many key points the O(k²) optimal pruning is skipped (the greedy chain is kept).
OPTIMAL_PRUNE_MAX_POINTS = 400


def key_points(cells: np.ndarray) -> np.ndarray:
    """Fig. 3: the start, the turning points and the goal of a polyline (drops collinear middles)."""
    pts = np.asarray(cells, dtype=np.float64)
    if len(pts) <= 2:
        return pts.copy()
    keep = [0]
    for i in range(1, len(pts) - 1):
        d0 = pts[i] - pts[keep[-1]]
        d1 = pts[i + 1] - pts[i]
        cross = d0[0] * d1[1] - d0[1] * d1[0]
        dot = d0[0] * d1[0] + d0[1] * d1[1]
        if abs(cross) > 1e-12 or dot < 0:
            keep.append(i)
    keep.append(len(pts) - 1)
    return pts[keep]


class Visibility:
    """The line-of-sight predicate used by smoothing, chosen once from the parameters."""

    def __init__(self, blocked: np.ndarray, clearance: float = 0.0, graze: bool = False):
        self.blocked = np.ascontiguousarray(blocked, dtype=np.bool_)
        self.clearance = float(clearance)
        self.graze = graze

    def __call__(self, a: np.ndarray, b: np.ndarray) -> bool:
        if self.graze and self.clearance == 0.0:
            return bool(los_exact(self.blocked, float(a[0]), float(a[1]), float(b[0]), float(b[1])))
        return bool(
            los_clear(self.blocked, float(a[0]), float(a[1]), float(b[0]), float(b[1]), self.clearance)
        )


def greedy_prune(pts: np.ndarray, visible: Visibility) -> np.ndarray:
    """Fig. 4: from the anchor, extend to the farthest visible point in order; it becomes the next anchor."""
    if len(pts) <= 2:
        return pts.copy()
    out = [pts[0]]
    anchor = 0
    i = 1
    while i < len(pts):
        j = i
        # advance while the next point is still visible from the anchor
        while j + 1 < len(pts) and visible(pts[anchor], pts[j + 1]):
            j += 1
        out.append(pts[j])
        anchor = j
        i = j + 1
    return np.array(out)


def optimal_prune(pts: np.ndarray, visible: Visibility) -> np.ndarray:
    """The shortest chain of the given points whose consecutive members see each other (DP over i < j)."""
    k = len(pts)
    if k <= 2:
        return pts.copy()
    dist = np.full(k, math.inf)
    prev = np.full(k, -1, dtype=np.int64)
    dist[0] = 0.0
    for j in range(1, k):
        for i in range(j - 1, -1, -1):
            if dist[i] == math.inf:
                continue
            if i == j - 1 or visible(pts[i], pts[j]):
                c = dist[i] + float(np.hypot(*(pts[j] - pts[i])))
                if c < dist[j] - 1e-12:
                    dist[j] = c
                    prev[j] = i
    chain = [k - 1]
    while chain[-1] != 0:
        chain.append(int(prev[chain[-1]]))
    return pts[chain[::-1]]


def refine(pts: np.ndarray, visible: Visibility, passes: int = 2, step: float = 0.5) -> np.ndarray:
    """Slide interior vertices to shorten the path while keeping both adjacent segments visible.

    For each interior vertex v between a and b, try candidate positions on a shrinking square lattice around
    v; accept the best that shortens |a-v| + |v-b| and keeps a-v and v-b visible. Then drop vertices made
    redundant (a sees b directly)."""
    p = np.array(pts, dtype=np.float64)
    if len(p) <= 2:
        return p
    for _ in range(passes):
        changed = False
        i = 1
        while i < len(p) - 1:
            a, v, b = p[i - 1], p[i], p[i + 1]
            if visible(a, b):
                p = np.delete(p, i, axis=0)
                changed = True
                continue
            best = v
            best_len = math.dist(a, v) + math.dist(v, b)
            h = step
            while h > 1.0 / 64:
                improved = False
                for ox in (-h, 0.0, h):
                    for oy in (-h, 0.0, h):
                        if ox == 0.0 and oy == 0.0:
                            continue
                        c = best + np.array([ox, oy])
                        L = math.dist(a, c) + math.dist(c, b)
                        if best_len - 1e-9 > L and visible(a, c) and visible(c, b):
                            best, best_len, improved = c, L, True
                if not improved:
                    h /= 2.0
            if best is not v:
                p[i] = best
                changed = True
            i += 1
        if not changed:
            break
    return p


def smooth(
    cells: np.ndarray,
    blocked: np.ndarray,
    *,
    clearance: float = 0.0,
    graze: bool = False,
    use_optimal_prune: bool = True,
    refine_passes: int = 2,
) -> np.ndarray:
    """The full smoothing pipeline: key points, LOS pruning (greedy as in Fig. 4, then optionally optimal),
    then optional vertex refinement. Returns float waypoints."""
    vis = Visibility(blocked, clearance=clearance, graze=graze)
    keys = key_points(cells)
    pts = greedy_prune(keys, vis)
    if use_optimal_prune and len(keys) <= OPTIMAL_PRUNE_MAX_POINTS:
        # the greedy chain is one chain over the key points; the optimal one is never longer
        pts = optimal_prune(keys, vis)
    if refine_passes > 0:
        pts = refine(pts, vis, passes=refine_passes)
    return pts
