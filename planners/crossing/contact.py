"""Contact geometry of the side view: the terrain, the robot's parts, their vertical gaps and contacts.

In side view the robot's running gear is four circles -- the rear and front main wheels (radius r, which are
also the flipper base pulleys) and the two flipper tip wheels (radius r_t) -- and the belts tangent to them:
the main track around the two main wheels, and each flipper's tapered belt from its base pulley to its tip
wheel. The chassis lies inside the main-track outline, so these parts are the only ones that touch the
terrain. The terrain (`Scene`) is a height profile: ground at z = 0, a step of height h whose top starts at
the vertical face x_step (and ends at x_far for an obstacle of finite length), as a closed solid.

Every part is convex and the terrain is piecewise flat, so the vertical gap of a part over a flat piece
[a, b] is its lower outline at the point of [a, b] closest to its lowest point -- an exact, closed-form
computation (`min_gap`, readable numpy; `part_gaps`, the compiled kernel `_part_gaps_kernel` per part; a
test checks that they agree). The contacts of a pose are the parts whose vertical gap to a terrain surface
(ground, step edge, step top, far edge, far ground) is below a tolerance; their x extent is the support span,
and the static stability margin is the distance of the CoG's ground projection to the nearer end of it.

The solver that uses these (`planners.crossing.simulator`) and the sequences that bisect on `part_gaps`
(`planners.crossing.strategies`) both import this module; it imports only the geometry.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba
import numpy as np

from .geometry import RobotGeometry, load_geometry


@dataclass(frozen=True)
class Scene:
    """The side view: the base starts at x = 0 on flat ground; the step face is at `x_step`."""

    height: float
    x_step: float
    length: float = math.inf  # length of the step top; finite -> the robot also descends the far side

    @property
    def x_far(self) -> float:
        return self.x_step + self.length


# ---------------------------------------------------------------------------------------------------------
# Kinematics and terrain
# ---------------------------------------------------------------------------------------------------------
def body_points(g: RobotGeometry, front: float, rear: float) -> dict[str, tuple[float, float]]:
    """Points of the side view in the body frame (origin: base point; x forward, z up)."""
    L, lf = g.main_axle_distance, g.flipper_length
    return {
        "rear_axle": (-L / 2, 0.0),
        "front_axle": (L / 2, 0.0),
        "front_tip": (L / 2 + lf * math.cos(front), lf * math.sin(front)),
        "rear_tip": (-L / 2 - lf * math.cos(rear), lf * math.sin(rear)),
        "cog": (g.cog_x, g.cog_z),
        "rear_point": (-L / 2, g.tracker_target_height),
    }


def to_world(p: tuple[float, float], x: float, z, pitch) -> tuple[np.ndarray, np.ndarray]:
    """Body point -> world (pitch positive nose-up); `z` and `pitch` may be arrays."""
    c, s = np.cos(pitch), np.sin(pitch)
    return x + p[0] * c - p[1] * s, z + p[0] * s + p[1] * c


def terrain_pieces(scene: Scene) -> list[tuple[float, float, float, str]]:
    """The flat pieces (a, b, height, surface) of the closed terrain solid."""
    xs, xe, h = scene.x_step, scene.x_far, scene.height
    pieces = [(-math.inf, xs, 0.0, "ground"), (xs, xe, h, "step_top")]
    if math.isfinite(xe):
        pieces.append((xe, math.inf, 0.0, "far_ground"))
    return pieces


def _tangents(c1x, c1z, r1, c2x, c2z, r2):
    """Both outer tangent segments of two circles (vectorised): [(p_x, p_z, q_x, q_z), ...]."""
    dx, dz = c2x - c1x, c2z - c1z
    d = np.hypot(dx, dz)
    ux, uz = dx / d, dz / d
    nx, nz = -uz, ux
    ca = (r1 - r2) / d
    sa = np.sqrt(np.maximum(0.0, 1.0 - ca * ca))
    out = []
    for sgn in (1.0, -1.0):
        mx, mz = ca * ux + sgn * sa * nx, ca * uz + sgn * sa * nz
        out.append((c1x + r1 * mx, c1z + r1 * mz, c2x + r2 * mx, c2z + r2 * mz))
    return out


def parts(g: RobotGeometry, x: float, z, pitch, front: float, rear: float):
    """World circles {name: (cx, cz, radius)} and belt segments {name: [(px, pz, qx, qz), ...]}."""
    bp = body_points(g, front, rear)
    r, rt = g.wheel_radius, g.flipper_tip_radius
    ra = to_world(bp["rear_axle"], x, z, pitch)
    fa = to_world(bp["front_axle"], x, z, pitch)
    ft = to_world(bp["front_tip"], x, z, pitch)
    rtp = to_world(bp["rear_tip"], x, z, pitch)
    circles = {
        "rear_wheel": (*ra, r),
        "front_wheel": (*fa, r),
        "front_flipper_tip": (*ft, rt),
        "rear_flipper_tip": (*rtp, rt),
    }
    belts = {
        "main_track": _tangents(*ra, r, *fa, r),
        "front_flipper_belt": _tangents(*fa, r, *ft, rt),
        "rear_flipper_belt": _tangents(*ra, r, *rtp, rt),
    }
    return circles, belts


def _circle_gap(cx, cz, rad, a, b, c):
    """Vertical gap of a circle's lower arc over the flat piece [a, b] at height c (inf when not above it)."""
    lo, hi = np.maximum(a, cx - rad), np.minimum(b, cx + rad)
    xq = np.clip(cx, lo, hi)
    gap = cz - np.sqrt(np.maximum(0.0, rad * rad - (xq - cx) ** 2)) - c
    return np.where(lo <= hi, gap, np.inf)


def _segment_gap(px, pz, qx, qz, a, b, c):
    """Vertical gap of a segment over the flat piece [a, b] at height c (inf when not above it)."""
    xmin, xmax = np.minimum(px, qx), np.maximum(px, qx)
    lo, hi = np.maximum(a, xmin), np.minimum(b, xmax)
    xlow = np.where(pz <= qz, px, qx)  # the segment's lowest point
    xq = np.clip(xlow, lo, hi)
    span = qx - px
    safe = np.where(np.abs(span) > 1e-12, span, 1.0)
    zq = np.where(np.abs(span) > 1e-12, pz + (xq - px) / safe * (qz - pz), np.minimum(pz, qz))
    return np.where(lo <= hi, zq - c, np.inf)


def min_gap(g: RobotGeometry, scene: Scene, x: float, z, pitch, front: float, rear: float):
    """The smallest vertical gap between any part and the terrain (negative = penetration)."""
    circles, belts = parts(g, x, z, pitch, front, rear)
    best = np.full(np.shape(pitch), np.inf)
    for a, b, c, _ in terrain_pieces(scene):
        for cx, cz, rad in circles.values():
            best = np.minimum(best, _circle_gap(cx, cz, rad, a, b, c))
        for segs in belts.values():
            for seg in segs:
                best = np.minimum(best, _segment_gap(*seg, a, b, c))
    return best


def rest_height(g: RobotGeometry, scene: Scene, x: float, pitch, front: float, rear: float):
    """z*(theta1): the lowest base height with no part below the terrain (the gap is linear in z)."""
    return -min_gap(g, scene, x, 0.0, pitch, front, rear)


# ---------------------------------------------------------------------------------------------------------
# Contacts and the stability margin
# ---------------------------------------------------------------------------------------------------------
def _contact_range_circle(cx, cz, rad, a, b, c, tol):
    """x range of a circle's lower arc within `tol` above the flat piece (or None)."""
    dz = cz - c - tol
    if dz >= rad:
        return None
    w = rad if dz <= 0 else math.sqrt(rad * rad - dz * dz)
    lo, hi = max(a, cx - w), min(b, cx + w)
    return (lo, hi) if lo <= hi else None


def _contact_range_segment(px, pz, qx, qz, a, b, c, tol):
    """x range of a segment within `tol` above the flat piece (or None)."""
    if px > qx:
        px, pz, qx, qz = qx, qz, px, pz
    lo, hi = max(a, px), min(b, qx)
    if lo > hi:
        return None
    if qx - px < 1e-12:
        return (lo, hi) if min(pz, qz) - c < tol else None
    k = (qz - pz) / (qx - px)
    z_lo, z_hi = pz + k * (lo - px), pz + k * (hi - px)
    if min(z_lo, z_hi) - c >= tol:
        return None
    if abs(k) < 1e-12:
        return (lo, hi)
    x_cut = px + (c + tol - pz) / k  # where the segment leaves the tolerance band
    return (lo, min(hi, x_cut)) if k > 0 else (max(lo, x_cut), hi)


def contacts(
    g: RobotGeometry, scene: Scene, x: float, z: float, pitch: float, front: float, rear: float, tol: float
) -> list[tuple[str, str, float, float]]:
    """Contacts of a pose: (part, surface, x_lo, x_hi). An edge contact is one confined to a step edge."""
    circles, belts = parts(g, x, z, pitch, front, rear)
    out = []
    edges = [(scene.x_step, "step_edge")] + (
        [(scene.x_far, "far_edge")] if math.isfinite(scene.x_far) else []
    )
    for a, b, c, surface in terrain_pieces(scene):
        found: list[tuple[str, tuple[float, float]]] = []
        for name, (cx, cz, rad) in circles.items():
            rng = _contact_range_circle(float(cx), float(cz), rad, a, b, c, tol)
            if rng:
                found.append((name, rng, float(cx)))
        for name, segs in belts.items():
            for seg in segs:
                px, pz, qx, qz = (float(v) for v in seg)
                rng = _contact_range_segment(px, pz, qx, qz, a, b, c, tol)
                if rng:
                    found.append((name, rng, px if pz <= qz else qx))
        for name, (lo, hi), x_low in found:
            # on the step top, a part whose lowest point lies beyond an edge rests on that edge
            label = surface
            if surface == "step_top":
                for ex, ename in edges:
                    if (ename == "step_edge" and x_low < ex) or (ename == "far_edge" and x_low > ex):
                        label = ename
            out.append((name, label, lo, hi))
    # merge duplicates (a belt's two tangents, or a part touching one surface twice)
    merged: dict[tuple[str, str], tuple[float, float]] = {}
    for name, label, lo, hi in out:
        if (name, label) in merged:
            plo, phi = merged[(name, label)]
            merged[(name, label)] = (min(plo, lo), max(phi, hi))
        else:
            merged[(name, label)] = (lo, hi)
    return [(n, s, lo, hi) for (n, s), (lo, hi) in merged.items()]


def stability_margin(
    g: RobotGeometry, x: float, z: float, pitch: float, cts: list[tuple[str, str, float, float]]
) -> float:
    """Distance from the CoG's ground projection to the nearer end of the support span (negative: outside)."""
    if not cts:
        return -math.inf
    lo = min(c[2] for c in cts)
    hi = max(c[3] for c in cts)
    xc, _ = to_world((g.cog_x, g.cog_z), x, z, pitch)
    xc = float(xc)
    return min(xc - lo, hi - xc)


# ---------------------------------------------------------------------------------------------------------
# Compiled gaps (the simulator's hot loop)
# ---------------------------------------------------------------------------------------------------------
@numba.njit(cache=True)
def _circle_gap_k(cx, cz, rad, a, b, c):
    lo, hi = max(a, cx - rad), min(b, cx + rad)
    if lo > hi:
        return np.inf
    xq = min(max(cx, lo), hi)
    return cz - math.sqrt(max(0.0, rad * rad - (xq - cx) ** 2)) - c


@numba.njit(cache=True)
def _segment_gap_k(px, pz, qx, qz, a, b, c):
    lo, hi = max(a, min(px, qx)), min(b, max(px, qx))
    if lo > hi:
        return np.inf
    xlow = px if pz <= qz else qx
    xq = min(max(xlow, lo), hi)
    if abs(qx - px) > 1e-12:
        return pz + (xq - px) / (qx - px) * (qz - pz) - c
    return min(pz, qz) - c


@numba.njit(cache=True)
def _part_gaps_kernel(dims, pa, pb, pc, x, z, pitch, front, rear, out):
    """Compiled twin of `min_gap`, per part: out = (main track + wheels, front flipper, rear flipper)."""
    L, r, rt, lf = dims[0], dims[1], dims[2], dims[3]
    bx = (-L / 2, L / 2, L / 2 + lf * math.cos(front), -L / 2 - lf * math.cos(rear))
    bz = (0.0, 0.0, lf * math.sin(front), lf * math.sin(rear))
    rad = (r, r, rt, rt)
    cth, sth = math.cos(pitch), math.sin(pitch)
    wx = np.empty(4)
    wz = np.empty(4)
    for i in range(4):
        wx[i] = x + bx[i] * cth - bz[i] * sth
        wz[i] = z + bx[i] * sth + bz[i] * cth
    out[0] = out[1] = out[2] = np.inf
    for j in range(pa.shape[0]):
        # circles: rear wheel, front wheel -> main; front tip -> front flipper; rear tip -> rear flipper
        for i in range(4):
            gap = _circle_gap_k(wx[i], wz[i], rad[i], pa[j], pb[j], pc[j])
            k = 0 if i < 2 else (1 if i == 2 else 2)
            out[k] = min(out[k], gap)
        # belts: (rear wheel, front wheel) main; (front wheel, front tip); (rear wheel, rear tip)
        for k in range(3):
            i1 = 0 if k != 1 else 1
            i2 = 1 if k == 0 else (2 if k == 1 else 3)
            dx, dz = wx[i2] - wx[i1], wz[i2] - wz[i1]
            d = math.hypot(dx, dz)
            ux, uz = dx / d, dz / d
            ca = (rad[i1] - rad[i2]) / d
            sa = math.sqrt(max(0.0, 1.0 - ca * ca))
            for sgn in (1.0, -1.0):
                mx, mz = ca * ux - sgn * sa * uz, ca * uz + sgn * sa * ux
                gap = _segment_gap_k(
                    wx[i1] + rad[i1] * mx,
                    wz[i1] + rad[i1] * mz,
                    wx[i2] + rad[i2] * mx,
                    wz[i2] + rad[i2] * mz,
                    pa[j],
                    pb[j],
                    pc[j],
                )
                out[k] = min(out[k], gap)


@functools.lru_cache(maxsize=64)
def _kernel_args(g: RobotGeometry, scene: Scene):
    """Packed inputs of the kernels (memoised: geometry and scene are frozen)."""
    dims = np.array(
        [g.main_axle_distance, g.wheel_radius, g.flipper_tip_radius, g.flipper_length, g.cog_x, g.cog_z]
    )
    pieces = terrain_pieces(scene)
    return (
        dims,
        np.array([p[0] for p in pieces]),
        np.array([p[1] for p in pieces]),
        np.array([p[2] for p in pieces]),
    )


def part_gaps(
    g: RobotGeometry, scene: Scene, x: float, z: float, pitch: float, front: float, rear: float
) -> np.ndarray:
    """Vertical gaps (main track with wheels, front flipper, rear flipper) of a pose to the terrain."""
    out = np.empty(3)
    _part_gaps_kernel(
        *_kernel_args(g, scene), float(x), float(z), float(pitch), float(front), float(rear), out
    )
    return out


def warm_up() -> None:
    """Compile (or load from numba's cache) `_part_gaps_kernel` with the argument types `part_gaps` passes;
    `planners.crossing.simulator.warm_up` (the "crossing" job of `planners.warmup`) calls this."""
    g = load_geometry()
    part_gaps(g, Scene(height=0.1, x_step=1.0), 0.0, 0.2, 0.0, g.flipper_home, g.flipper_home)
