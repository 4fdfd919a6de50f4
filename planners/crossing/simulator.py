"""Quasi-static 2-D side-view simulator of a flipper crossing (section 2.4; the experiment of section 3.3).

Idea
----
In side view the robot's running gear is four circles -- the rear and front main wheels (radius r, which are
also the flipper base pulleys) and the two flipper tip wheels (radius r_t) -- and the belts tangent to them:
the main track around the two main wheels, and each flipper's tapered belt from its base pulley to its tip
wheel. The chassis lies inside the main-track outline, so these parts are the only ones that touch the
terrain. The terrain is a height profile: ground at z = 0, a step of height h whose top starts at the vertical
face x_step (and ends at x_far for an obstacle of finite length), as a closed solid.

A pose is (x, z, theta1) of the base point (midpoint of the main axles) plus the two flipper angles. Each
simulator step:

1. the commanded motion sets the flipper angles and the horizontal position of the CoG (the tracks push the
   robot forward; with that force through the CoG the pitch is left to the contacts, which slide as needed --
   a quasi-static simplification);
2. for a pitch theta1, the robot is lowered until it touches: z*(theta1) is the lowest base height at which no
   part is below the terrain. Every part is convex and the terrain is piecewise flat, so the vertical gap of a
   part over a flat piece [a, b] is its lower outline at the point of [a, b] closest to its lowest point --
   an exact, closed-form computation;
3. theta1 is chosen by descending the CoG height z*(theta1) + z_cog(theta1) *from the previous pitch* to the
   nearest local minimum: the pose continuous with the previous one, not a global minimum (which would let
   the robot jump through barriers).

The step's result is rejected (the crossing fails) when it is not a quasi-static motion: the base height
jumps, or a wheel touches a step edge with its centre below it (a part ran into a vertical face: *blocked*);
the pitch runs away (*tipping*); or the CoG does not lie over the span of the supporting contacts (the static
stability margin is negative; such a pose is not recorded). The contacts are the parts whose vertical gap to a
terrain surface (ground, step edge, step top, far edge, far ground) is below a tolerance; their x extent is
the support span. A flipper in "maintain contact" mode holds its angle during a move, then follows the terrain
down (never lifting the robot).

The hot loops (`_part_gaps_kernel`, `_energy_kernel`, `_settle_kernel`) are numba twins of the readable numpy
functions `min_gap` / `rest_height` beside them; a test checks that they agree.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numba
import numpy as np

from planners.params import ParamError

from .geometry import RobotGeometry, load_geometry
from .strategies import CrossingConfig, Scene, Step, strategy_steps

CIRCLES = ("rear_wheel", "front_wheel", "front_flipper_tip", "rear_flipper_tip")
BELTS = ("main_track", "front_flipper_belt", "rear_flipper_belt")


@dataclass
class Timeline:
    """The simulator output sampled at a fixed rate. Angles in radians, lengths in metres.

    `z_rear_point` is the height above the ground of the point above the rear axle (the paper's laser-tracker
    target ball, `tracker_target_height` above the axle line); `contacts[k]` lists ``part@surface`` strings;
    `phase[k]` indexes the step being executed; `margin[k]` is the static stability margin.
    """

    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    pitch: np.ndarray
    front: np.ndarray
    rear: np.ndarray
    z_rear_point: np.ndarray
    margin: np.ndarray
    phase: np.ndarray
    contacts: list[tuple[str, ...]]

    def __len__(self) -> int:
        return len(self.t)


@dataclass
class SimResult:
    ok: bool
    failure: str | None  # why the crossing failed, or None
    timeline: Timeline
    phases: list[tuple[str, str, float, float]]  # (label, description, t0, t1)
    peak_pitch: float  # max |theta1| over the timeline, rad
    min_margin: float  # min static stability margin over the run (incl. a rejected last pose), m
    final: dict[str, float] = field(default_factory=dict)
    on_top: bool = False  # every contact of the final pose is on the step top (climb only)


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


def terrain_height(scene: Scene, x: np.ndarray) -> np.ndarray:
    """Height of the terrain surface at x (the closed step counts at its faces)."""
    x = np.asarray(x, dtype=float)
    return np.where((x >= scene.x_step) & (x <= scene.x_far), scene.height, 0.0)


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
# The quasi-static solver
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


@numba.njit(cache=True)
def _energy_kernel(dims, pa, pb, pc, x_cog, pitches, front, rear, e_out, x_out, z_out):
    """For each pitch, with the CoG at horizontal position x_cog: base x, z*(theta1) and the CoG height.

    z*(theta1) is minus the smallest gap of the robot placed at z = 0 (the gap is linear in z).
    """
    gaps = np.empty(3)
    cgx, cgz = dims[4], dims[5]
    for k in range(pitches.shape[0]):
        c, s = math.cos(pitches[k]), math.sin(pitches[k])
        x = x_cog - (cgx * c - cgz * s)
        _part_gaps_kernel(dims, pa, pb, pc, x, 0.0, pitches[k], front, rear, gaps)
        z = -min(gaps[0], min(gaps[1], gaps[2]))
        x_out[k] = x
        z_out[k] = z
        e_out[k] = z + cgx * s + cgz * c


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


def _energy(g: RobotGeometry, scene: Scene, x_cog: float, pitch: np.ndarray, front: float, rear: float):
    """CoG height, base x and base z*(theta1) over an array of pitches (compiled kernel)."""
    e, x, z = np.empty(len(pitch)), np.empty(len(pitch)), np.empty(len(pitch))
    _energy_kernel(
        *_kernel_args(g, scene),
        float(x_cog),
        np.ascontiguousarray(pitch, dtype=np.float64),
        float(front),
        float(rear),
        e,
        x,
        z,
    )
    return e, x, z


@numba.njit(cache=True)
def _descend(values, i):
    """Index of the local minimum reached by walking downhill from index i."""
    n = len(values)
    while True:
        best = i
        if i > 0 and values[i - 1] < values[best] - 1e-12:
            best = i - 1
        if i < n - 1 and values[i + 1] < values[best] - 1e-12:
            best = i + 1
        if best == i:
            return i
        i = best


@numba.njit(cache=True)
def _settle_kernel(dims, pa, pb, pc, x_cog, front, rear, pitch0, max_travel):
    """The downhill walk of `settle`, compiled: grids of 31, 21 and 11 pitches of half-width 1.5, 0.1 and
    0.005 degrees, each re-centred until the minimum lies inside it."""
    p = pitch0
    travel = 0.0
    halves = (math.radians(1.5), math.radians(0.1), math.radians(0.005))
    sizes = (31, 21, 11)
    for level in range(3):
        half, n = halves[level], sizes[level]
        grid = np.empty(n)
        e = np.empty(n)
        xs = np.empty(n)
        zs = np.empty(n)
        while True:
            for k in range(n):
                grid[k] = p - half + 2 * half * k / (n - 1)
            _energy_kernel(dims, pa, pb, pc, x_cog, grid, front, rear, e, xs, zs)
            i = _descend(e, n // 2)
            travel += abs(grid[i] - p)
            p = grid[i]
            if (0 < i < n - 1) or travel > max_travel:
                break
        if travel > max_travel:
            break
    one = np.array([p])
    e1, x1, z1 = np.empty(1), np.empty(1), np.empty(1)
    _energy_kernel(dims, pa, pb, pc, x_cog, one, front, rear, e1, x1, z1)
    return p, x1[0], z1[0], travel


def settle(
    g: RobotGeometry,
    scene: Scene,
    x_cog: float,
    front: float,
    rear: float,
    pitch0: float,
    max_travel: float = math.radians(45),
) -> tuple[float, float, float, float]:
    """Resting pose continuous with pitch0, the CoG at horizontal position x_cog: (pitch, x, z, pitch travel).

    A coarse-to-fine downhill walk in pitch from pitch0 to the nearest local minimum of the CoG height
    (compiled; `_energy` gives the same CoG height for any array of pitches).
    """
    p, x, z, travel = _settle_kernel(
        *_kernel_args(g, scene), float(x_cog), float(front), float(rear), float(pitch0), float(max_travel)
    )
    return float(p), float(x), float(z), float(travel)


def simulate(
    steps: tuple[Step, ...] | list[Step], scene: Scene, g: RobotGeometry, cfg: CrossingConfig | None = None
) -> SimResult:
    """Replay `steps` on `scene`; stop at the first non-quasi-static move (see the module docstring).

    The drive moves the CoG's horizontal position: the tracks push the robot forward, and the horizontal force
    acting through the CoG leaves the pitch to the contacts, so a resting pose has contacts on both sides of
    the CoG. The robot starts level on the ground with its base point at x = 0 and the flippers at home.
    """
    cfg = cfg or CrossingConfig()
    dt = 1.0 / cfg.sample_rate
    m = cfg.substeps
    front = rear = g.flipper_home
    xc = g.cog_x  # the driven coordinate: the CoG's horizontal position
    pitch, x, z, _ = settle(g, scene, xc, front, rear, 0.0)
    rows: list[tuple[float, ...]] = []
    cts_rows: list[tuple[str, ...]] = []
    phases: list[tuple[str, str, float, float]] = []
    failure: str | None = None
    t = 0.0
    bp_rear = (-g.main_axle_distance / 2, g.tracker_target_height)

    def record(k_phase: int) -> float:
        """Append the pose to the timeline if it is accepted (CoG over the support span); return the margin."""
        cts = contacts(g, scene, x, z, pitch, front, rear, cfg.contact_tol)
        margin = stability_margin(g, x, z, pitch, cts)
        if margin >= 0:
            _, zr = to_world(bp_rear, x, z, pitch)
            rows.append((t, x, z, pitch, front, rear, float(zr), margin, k_phase))
            cts_rows.append(tuple(sorted(f"{n}@{s}" for n, s, _, _ in cts)))
        return margin

    worst = record(0)  # includes the margin of a rejected pose, which ends the run
    for k, st in enumerate(steps):
        n_samples = max(1, math.ceil(st.duration * cfg.sample_rate - 1e-9))
        t0 = t
        xc0, f0, r0 = xc, front, rear
        n_sub = n_samples * m
        max_turn = cfg.flipper_rate * dt / m
        for j in range(1, n_sub + 1):
            u = j / n_sub
            dw, fw = st.drive_window, st.flipper_window
            ud = min(1.0, max(0.0, (u - dw[0]) / max(1e-9, dw[1] - dw[0])))
            uf = min(1.0, max(0.0, (u - fw[0]) / max(1e-9, fw[1] - fw[0])))
            # a flipper told to "maintain contact" holds its angle, then follows the terrain down (never lifts)
            f_cmd = front if st.front_contact else f0 + uf * (st.front - f0)
            r_cmd = rear if st.rear_contact else r0 + uf * (st.rear - r0)
            target = (xc0 + ud * st.drive, f_cmd, r_cmd)
            pose, failure = _advance(g, scene, cfg, (xc, front, rear, pitch, z), target)
            if failure is not None:
                failure = f"step ({st.label}) at t = {t0 + u * n_samples * dt:.2f} s: {failure}"
                break
            xc, front, rear = target
            pitch, x, z = pose
            if st.front_contact:
                front = _follow_down(g, scene, cfg, (x, z, pitch, front, rear), 1, st.front, max_turn)
            if st.rear_contact:
                rear = _follow_down(g, scene, cfg, (x, z, pitch, front, rear), 2, st.rear, max_turn)
            if j % m == 0:
                t = t0 + (j // m) * dt
                margin = record(k)
                worst = min(worst, margin)
                if margin < 0:
                    failure = (
                        f"step ({st.label}) at t = {t:.2f} s: the CoG is outside the support span "
                        f"(stability margin {margin:.3f} m)"
                    )
                    break
        phases.append((st.label, st.description, t0, t))
        if failure is not None:
            break

    arr = np.array(rows, dtype=float)
    # the result ends at the last accepted pose (a rejected one is reported in `failure`, not recorded)
    t, x, z, pitch, front, rear = (float(v) for v in arr[-1, :6])
    if phases:
        lab, desc, t0, _ = phases[-1]
        phases[-1] = (lab, desc, min(t0, t), t)
    tl = Timeline(
        t=arr[:, 0],
        x=arr[:, 1],
        z=arr[:, 2],
        pitch=arr[:, 3],
        front=arr[:, 4],
        rear=arr[:, 5],
        z_rear_point=arr[:, 6],
        margin=arr[:, 7],
        phase=arr[:, 8].astype(int),
        contacts=cts_rows,
    )
    final_cts = contacts(g, scene, x, z, pitch, front, rear, cfg.contact_tol)
    on_top = bool(final_cts) and all(s in ("step_top", "step_edge") for _, s, _, _ in final_cts)
    return SimResult(
        ok=failure is None,
        failure=failure,
        timeline=tl,
        phases=phases,
        peak_pitch=float(np.max(np.abs(tl.pitch))),
        min_margin=float(min(worst, np.min(tl.margin))),
        final={"x": x, "z": z, "pitch": pitch, "front": front, "rear": rear},
        on_top=on_top,
    )


def _follow_down(
    g: RobotGeometry,
    scene: Scene,
    cfg: CrossingConfig,
    pose: tuple[float, ...],
    which: int,
    bound: float,
    max_turn: float,
) -> float:
    """Lower flipper `which` (1 front, 2 rear) toward `bound` until it touches the terrain, at most max_turn."""
    x, z, pitch, front, rear = pose
    cur = front if which == 1 else rear

    def gap(angle: float) -> float:
        f, r = (angle, rear) if which == 1 else (front, angle)
        return float(part_gaps(g, scene, x, z, pitch, f, r)[which])

    if gap(cur) <= cfg.contact_tol / 4 or cur <= bound:
        return cur
    lo = max(bound, cur - max_turn)
    if gap(lo) > 0:
        return lo
    hi = cur  # gap(hi) > 0 >= gap(lo): bisect for the touching angle, staying on the free side
    for _ in range(30):
        mid = (lo + hi) / 2
        if gap(mid) > 0:
            hi = mid
        else:
            lo = mid
    return hi


def _wheel_on_face(
    g: RobotGeometry,
    scene: Scene,
    cfg: CrossingConfig,
    x: float,
    z: float,
    pitch: float,
    front: float,
    rear: float,
) -> str | None:
    """A wheel touching a step edge with its centre below the edge: the edge pushes it down and back, it cannot
    carry it up (no quasi-static climb); the name of the wheel, or None."""
    bp = body_points(g, front, rear)
    c, s = math.cos(pitch), math.sin(pitch)
    edges = [scene.x_step] + ([scene.x_far] if math.isfinite(scene.x_far) else [])
    for name, key, rad in (
        ("rear_wheel", "rear_axle", g.wheel_radius),
        ("front_wheel", "front_axle", g.wheel_radius),
        ("front_flipper_tip", "front_tip", g.flipper_tip_radius),
        ("rear_flipper_tip", "rear_tip", g.flipper_tip_radius),
    ):
        bx, bz = bp[key]
        cx, cz = x + bx * c - bz * s, z + bx * s + bz * c
        for ex in edges:
            if cz < scene.height and math.hypot(cx - ex, cz - scene.height) < rad + cfg.contact_tol:
                return name
    return None


def _advance(
    g: RobotGeometry,
    scene: Scene,
    cfg: CrossingConfig,
    state: tuple[float, ...],
    target: tuple[float, float, float],
) -> tuple[tuple[float, float, float], str | None]:
    """Move from `state` (x_cog, front, rear, pitch, z) to the commanded `target` (x_cog, front, rear).

    Returns the new (pitch, base x, base z). A move whose pose changes more than the jump thresholds is retried
    in 8 smaller moves; if one of those still jumps, the motion is not quasi-static and the reason is returned.
    """
    x0, f0, r0, p0, z0 = state
    bad = None
    for n in (1, 8):
        p, z, xb = p0, z0, math.nan
        bad = None
        for i in range(1, n + 1):
            u = i / n
            xi, fi, ri = (x0 + u * (target[0] - x0), f0 + u * (target[1] - f0), r0 + u * (target[2] - r0))
            p_new, x_new, z_new, travel = settle(g, scene, xi, fi, ri, p)
            if z_new - z > cfg.jump_z:
                bad = (
                    f"blocked: a part ran into the step face (the base would jump {1000 * (z_new - z):.0f} mm "
                    "up in one move)"
                )
            elif travel > cfg.jump_pitch or abs(z_new - z) > cfg.jump_z:
                bad = (
                    f"tipping: the robot rotated {math.degrees(travel):.1f} deg in one move (no quasi-static "
                    "pose near the previous one)"
                )
            else:
                wheel = _wheel_on_face(g, scene, cfg, x_new, z_new, p_new, fi, ri)
                if wheel:
                    bad = f"blocked: the {wheel.replace('_', ' ')} meets the step face above its axle"
            if bad:
                break
            p, xb, z = p_new, x_new, z_new
        if bad is None:
            return (p, xb, z), None
    return (p0, math.nan, z0), bad


# ---------------------------------------------------------------------------------------------------------
# Planning a crossing: Table I, then the simulator as a check
# ---------------------------------------------------------------------------------------------------------
@dataclass
class CrossingPlan:
    """The answer to "can the robot cross a step of height h, and how": see `plan_crossing`."""

    height: float
    h_max: float
    classification: str
    strategy: str | None
    passable: bool
    reason: str
    steps: tuple[Step, ...]
    sim: SimResult | None
    length: float = math.inf

    @property
    def duration(self) -> float:
        return sum(s.duration for s in self.steps) if self.steps else math.nan

    def to_json(self) -> dict:
        sim = self.sim
        tl = sim.timeline if sim is not None else None
        return {
            "height": self.height,
            "h_max": self.h_max,
            "classification": self.classification,
            "strategy": self.strategy,
            "passable": self.passable,
            "reason": self.reason,
            "length": None if math.isinf(self.length) else self.length,
            "phases": [
                {"label": lab, "description": d, "t0": round(t0, 6), "t1": round(t1, 6)}
                for lab, d, t0, t1 in (sim.phases if sim else [])
            ],
            "timeline": []
            if tl is None
            else [
                [
                    round(float(tl.t[k]), 4),
                    round(float(tl.x[k]), 5),
                    round(float(tl.z[k]), 5),
                    round(math.degrees(tl.pitch[k]), 4),
                    round(math.degrees(tl.front[k]), 4),
                    round(math.degrees(tl.rear[k]), 4),
                    round(float(tl.z_rear_point[k]), 5),
                ]
                for k in range(len(tl))
            ],
            "peak_pitch_deg": None if sim is None else round(math.degrees(sim.peak_pitch), 4),
            "min_stability_margin": None if sim is None else round(sim.min_margin, 5),
        }


STRATEGY_ALIASES = {
    "auto": "auto",
    "1": "strategy-1",
    "2": "strategy-2",
    "strategy-1": "strategy-1",
    "strategy-2": "strategy-2",
}


def plan_crossing(
    h: float,
    geometry: RobotGeometry | None = None,
    strategy: str = "auto",
    *,
    length: float = math.inf,
    cfg: CrossingConfig | None = None,
) -> CrossingPlan:
    """Classify a step (Table I with the geometry's h_max), then simulate the sequence as a check.

    `strategy` is "auto" (Table I), "1"/"strategy-1" or "2"/"strategy-2". `length` is the length of the step
    top; a finite one adds the descent off the far side. The crossing is refused, with the reason, when
    h > h_max, when the top is too short to stand on, or when the simulated crossing is not quasi-static or
    lets the stability margin go negative.
    """
    from .classify import IMPASSABLE, check_height, classify

    g = geometry or load_geometry()
    cfg = cfg or CrossingConfig()
    h = check_height(h)
    key = STRATEGY_ALIASES.get(str(strategy).strip().lower())
    if key is None:
        raise ParamError("strategy", f"must be one of auto, 1, 2; got {strategy!r}")
    if not (isinstance(length, int | float) and length > 0) or math.isnan(length):
        raise ParamError("length", f"must be > 0 m (or inf for a long plateau), got {length!r}")
    cls = classify(h, g.h_max)
    chosen = cls if key == "auto" else key
    if cls == IMPASSABLE:
        return CrossingPlan(
            h,
            g.h_max,
            cls,
            None,
            False,
            f"h = {h:.3f} m exceeds h_max = {g.h_max:.2f} m (Table I: unable to pass through)",
            (),
            None,
            length,
        )
    need = g.body_length + g.wheel_radius + cfg.end_margin
    if length < need:
        return CrossingPlan(
            h,
            g.h_max,
            cls,
            chosen,
            False,
            f"the step top ({length:.2f} m) is too short to "
            f"stand on; the sequences need at least {need:.2f} m",
            (),
            None,
            length,
        )
    scene = Scene(h, g.main_axle_distance / 2 + cfg.start_gap, length)
    steps = strategy_steps(chosen, scene, g, cfg)
    sim = simulate(steps, scene, g, cfg)
    final_cts = contacts(
        g,
        scene,
        sim.final["x"],
        sim.final["z"],
        sim.final["pitch"],
        sim.final["front"],
        sim.final["rear"],
        cfg.contact_tol,
    )
    where = "far_ground" if math.isfinite(length) else "step_top"
    ends_right = bool(final_cts) and all(s in (where, "step_edge") for _, s, _, _ in final_cts)
    if not sim.ok:
        reason = f"simulated {chosen} fails: {sim.failure}"
    elif sim.min_margin <= 0:
        reason = f"simulated {chosen}: the stability margin reaches {sim.min_margin:.3f} m"
    elif not ends_right:
        reason = f"simulated {chosen} does not end on the {where.replace('_', ' ')}"
    else:
        reason = ""
    return CrossingPlan(h, g.h_max, cls, chosen, reason == "", reason, steps, sim, length)


def warm_up() -> None:
    """Compile (or load from numba's cache) the simulator's kernels: one crossing of a 0.1 m step, as the
    Crossing tab and the step costs of the planners run it; see `planners.warmup`."""
    from .classify import classify
    from .geometry import load_geometry
    from .strategies import Scene, strategy_steps

    g = load_geometry()
    scene = Scene(height=0.1, x_step=1.0)
    simulate(strategy_steps(classify(0.1, g.h_max), scene, g), scene, g)
