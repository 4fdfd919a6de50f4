"""Quasi-static 2-D side-view simulator of a flipper crossing (section 2.4; the experiment of section 3.3).

Idea
----
The robot's parts (wheels, flipper tips, belts), the terrain (`Scene`), their vertical gaps and the contacts
are in `planners.crossing.contact`; the sequences replayed here are in `planners.crossing.strategies`.

A pose is (x, z, theta1) of the base point (midpoint of the main axles) plus the two flipper angles. Each
simulator step:

1. the commanded motion sets the flipper angles and the horizontal position of the CoG (the tracks push the
   robot forward; with that force through the CoG the pitch is left to the contacts, which slide as needed --
   a quasi-static simplification);
2. for a pitch theta1, the robot is lowered until it touches: z*(theta1) is the lowest base height at which no
   part is below the terrain (the exact closed-form gaps of `planners.crossing.contact`);
3. theta1 is chosen by descending the CoG height z*(theta1) + z_cog(theta1) *from the previous pitch* to the
   nearest local minimum: the pose continuous with the previous one, not a global minimum (which would let
   the robot jump through barriers).

The step's result is rejected (the crossing fails) when it is not a quasi-static motion: the base height
jumps, or a wheel touches a step edge with its centre below it (a part ran into a vertical face: *blocked*);
the pitch runs away (*tipping*); or the CoG does not lie over the span of the supporting contacts (the static
stability margin is negative; such a pose is not recorded). A flipper in "maintain contact" mode holds its angle during a move, then follows the terrain
down (never lifting the robot).

The hot loops (`_energy_kernel`, `_settle_kernel`, on top of `contact._part_gaps_kernel`) are numba twins of
the readable numpy functions `contact.min_gap` / `contact.rest_height`; a test checks that they agree.
`plan_crossing` (Table I, then this simulator as a check) is the one entry point of the crossing package: the
CLI (`trenchnav cross`), `trenchnav bench fig11`, the dashboard's Crossing tab and the step costs call it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from planners.params import ParamError

from .classify import IMPASSABLE, check_height, classify
from .contact import (
    Scene,
    _kernel_args,
    _part_gaps_kernel,
    body_points,
    contacts,
    part_gaps,
    stability_margin,
    to_world,
)
from .contact import warm_up as _warm_up_contact
from .geometry import RobotGeometry, load_geometry
from .strategies import CrossingConfig, Step, strategy_steps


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
# The quasi-static solver
# ---------------------------------------------------------------------------------------------------------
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
    scene: Scene | None = None  # the side view that was simulated (None when nothing was simulated)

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
    enforce_h_max: bool = True,
) -> CrossingPlan:
    """Classify a step (Table I with the geometry's h_max), then simulate the sequence as a check.

    The one entry point of the crossing package: `trenchnav cross`, `trenchnav bench fig11`, the dashboard's
    Crossing tab and the global planners' step costs all ask it, so they judge a height the same way.

    `strategy` is "auto" (Table I), "1"/"strategy-1" or "2"/"strategy-2". `length` is the length of the step
    top; a finite one adds the descent off the far side. The crossing is refused, with the reason, when
    h > h_max, when the top is too short to stand on, or when the simulated crossing is not quasi-static or
    lets the stability margin go negative. `enforce_h_max=False` (with a named strategy) simulates even above
    h_max -- the sweep of `bench fig11`, to see where the physics stops; the plan is then judged by the
    simulation alone. The returned plan carries the simulated `scene` and the timeline (`sim.timeline`).
    """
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
    if chosen == IMPASSABLE and not enforce_h_max:
        raise ParamError("strategy", "name strategy 1 or 2 to simulate a step above h_max")
    if cls == IMPASSABLE and enforce_h_max:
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
    return CrossingPlan(h, g.h_max, cls, chosen, reason == "", reason, steps, sim, length, scene)


def warm_up() -> None:
    """Compile (or load from numba's cache) the simulator's kernels: one crossing of a 0.1 m step, as the
    Crossing tab and the step costs of the planners run it; see `planners.warmup`."""
    _warm_up_contact()
    g = load_geometry()
    scene = Scene(height=0.1, x_step=1.0)
    simulate(strategy_steps(classify(0.1, g.h_max), scene, g), scene, g)
