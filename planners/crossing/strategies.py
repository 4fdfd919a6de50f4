"""The crossing sequences of section 2.4 as data: strategy 1 steps (a)-(h), strategy 2 steps (a)-(i).

Each `Step` is a label, the paper's description, flipper joint targets (front, rear, radians, in the sign
convention of `planners.crossing.geometry`: 0 = stretched out fore/aft, positive = tip raised), a base motion
(a drive distance in metres, 0 = stop) and a duration. The flipper targets and distances depend on the step
height h and on the geometry; `strategy_steps` computes them with the closed-form geometry below, but what it
returns is plain data the simulator replays and the dashboard captions.

Geometry used for the targets (r main wheel radius, r_t flipper tip radius, l_f flipper length, L main axle
distance, beta = asin((r - r_t)/l_f) the angle of a flipper's tapered lower belt to its centre line):

- (b) the front flipper tip wheel rests on the step edge when its centre is right above the edge:
  phi_b = asin((h + r_t - r)/l_f), with the front axle d_b = l_f cos(phi_b) from the step face (where step
  (a) stops).
- (c) the front flipper's lower belt is level when phi_f + theta1 = -beta; theta1 is estimated from the rear
  flipper tip on the ground and the front axle at h + r (belt lying on the edge at height h):
  r_t + l_f sin(theta1 - phi_r) + L sin(theta1) = h + r.
- levelling the body on a step of height h with the rear flipper tip on the ground needs the rear axle at
  h + r (+ a small clearance): phi_r = -asin((h + r + c - r_t)/l_f). At h = l_f + r_t - r (0.30 m, h_max)
  this is -90 deg: the rear flipper stands perpendicular to the ground, the paper's strategy 2 step (d).

Descending off the far side of an obstacle of finite length is beyond the paper; its steps D1-D9 are ours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from planners.params import param

from .classify import check_height
from .contact import Scene, part_gaps
from .geometry import RobotGeometry


@dataclass(frozen=True)
class CrossingConfig:
    """Tunables of the crossing sequences and the side-view simulator."""

    drive_speed: float = param(
        0.10,
        lo=0.01,
        hi=1.0,
        unit="m/s",
        source="our choice: slow, careful crossing speed (the paper's runs were operated by hand)",
        help="track speed while crossing",
    )
    flipper_rate: float = param(
        0.5236, lo=0.05, hi=3.0, unit="rad/s", source="our choice: 30 deg/s", help="flipper joint speed"
    )
    raise_angle: float = param(
        1.0472,
        lo=0.5,
        hi=1.6,
        unit="rad",
        source="our choice: 60 deg, front flipper tip above any step up to h_max while approaching",
        help="approach angle of the front flipper in step (a)",
    )
    press_angle: float = param(
        0.0349,
        lo=0.0,
        hi=0.2,
        unit="rad",
        source="our choice: 2 deg past contact",
        help="how far a flipper is lowered past contact when 'pressing down'",
    )
    rear_clearance: float = param(
        0.01,
        lo=0.0,
        hi=0.05,
        unit="m",
        source="our choice",
        help="height by which the levelled rear wheel clears the step edge",
    )
    cog_clearance: float = param(
        0.10,
        lo=0.02,
        hi=0.3,
        unit="m",
        source="our choice",
        help="how far past the vertical face the CoG is driven in 'until the CoG completely crosses'",
    )
    start_gap: float = param(
        0.70, lo=0.5, hi=3.0, unit="m", source="our choice", help="front axle to step face at t = 0"
    )
    end_margin: float = param(
        0.10, lo=0.02, hi=1.0, unit="m", source="our choice", help="how far the rear wheel ends past the edge"
    )
    sample_rate: float = param(20.0, lo=5.0, hi=200.0, unit="Hz", source="our choice", help="timeline rate")
    substeps: int = param(
        4,
        lo=1,
        hi=50,
        source="our choice: per timeline sample; keeps each quasi-static move below ~1.5 mm and ~0.4 deg",
        help="simulator steps per timeline sample",
    )
    contact_tol: float = param(
        0.002,
        lo=1e-4,
        hi=0.01,
        unit="m",
        source="our choice",
        help="gap below which a part counts as in contact",
    )
    jump_z: float = param(
        0.01,
        lo=0.002,
        hi=0.1,
        unit="m",
        source="our choice",
        help="base height change in one simulator step that counts as a jump (blocked by a face)",
    )
    jump_pitch: float = param(
        0.035,
        lo=0.005,
        hi=0.2,
        unit="rad",
        source="our choice: 2 deg",
        help="pitch change in one simulator step that counts as tipping",
    )
    min_phase: float = param(
        0.5, lo=0.05, hi=5.0, unit="s", source="our choice", help="shortest step duration"
    )


@dataclass(frozen=True)
class Step:
    """One step of a crossing sequence (see the module docstring)."""

    label: str
    description: str
    front: float  # front flipper target, rad
    rear: float  # rear flipper target, rad
    drive: float  # base advance in metres during the step (0 = stop)
    duration: float  # seconds
    drive_window: tuple[float, float] = (0.0, 1.0)  # fraction of the duration during which the base moves
    flipper_window: tuple[float, float] = (0.0, 1.0)  # fraction of the duration during which flippers move
    front_contact: bool = False  # "maintain contact": hold, and follow the terrain down to `front` at most
    rear_contact: bool = False


# The paper's descriptions, section 2.4 (verbatim).
STRATEGY_1_TEXT = {
    "a": "The robot halts its forward movement at an appropriate distance from the vertical face of the obstacle.",
    "b": "Lower the front flipper until its end rests on the edge of the convex surface, simultaneously pressing "
    "down the rear flipper to maintain ground contact.",
    "c": "Further lower the front flipper to elevate the robot until the lower edge of the front flipper's track "
    "is level.",
    "d": "Proceed by advancing until the robot's front wheels are positioned on the edge of the convex surface, "
    "then stop.",
    "e": "Lower the front flipper to maintain contact with the ground, reducing the risk of the robot tipping as "
    "its center of gravity crosses the vertical face of the convex surface.",
    "f": "Continue moving forward until the robot's center of gravity completely crosses the convex surface and "
    "then stop.",
    "g": "Raise the front flipper to level the robot, ensuring full ground contact with its tracks while pressing "
    "down the rear flipper.",
    "h": "Finally, continue forward motion until no longer suspended, retracting both front and rear flippers to "
    "complete the obstacle-crossing action.",
}
STRATEGY_2_TEXT = {
    "a": "The robot halts its forward movement at an appropriate distance from the vertical face of the convex "
    "surface.",
    "b": "Lower the front flipper until its end rests on the edge of the convex surface, while simultaneously "
    "lowering the rear flipper to maintain ground contact.",
    "c": "Continue lowering the front flipper to lift the robot until the lower edge of the front flipper's track "
    "is level with the robot.",
    "d": "Lower the rear flipper to further lift the robot, ensuring it remains perpendicular to the ground, "
    "achieving a greater obstacle-crossing height.",
    "e": "The robot then advances until its front wheels are on the edge of the convex obstacle, then stops.",
    "f": "Lower the front flipper to maintain contact with the ground, minimizing the risk of the robot tipping "
    "as its center of gravity crosses the vertical face of the convex surface.",
    "g": "Continue forward until the robot's center of gravity completely crosses the convex surface, then stop.",
    "h": "Lift the front flipper to level the robot, ensuring full ground contact with its tracks.",
    "i": "Finally, continue forward while retracting both front and rear flippers to complete the "
    "obstacle-crossing action.",
}
DESCENT_TEXT = {
    "D1": "(ours) Drive on until the front wheel is past the far edge, the main tracks resting on the edge.",
    "D2": "(ours) Lower the front flipper until its tip presses on the lower ground.",
    "D3": "(ours) Drive on, the front flipper carrying the front, until the centre of gravity is past the far "
    "edge and the rear wheel reaches it.",
    "D4": "(ours) Press the rear flipper down onto the step top behind the rear wheel.",
    "D5": "(ours) Drive on until the rear wheel is past the far edge, the rear flipper carrying the rear.",
    "D6": "(ours) Raise the front flipper and lower the rear one together, lowering the body level by a third.",
    "D7": "(ours) Keep lowering the body level, to two thirds of the way down.",
    "D8": "(ours) Finish lowering the body until the main tracks rest on the ground.",
    "D9": "(ours) Drive away, retracting the flippers once the rear flipper is clear of the obstacle.",
}


def _front_on_edge_angle(h: float, g: RobotGeometry) -> float:
    """phi_b: front flipper angle putting the tip-wheel centre right above the edge (body level on the ground)."""
    s = (h + g.flipper_tip_radius - g.wheel_radius) / g.flipper_length
    return math.asin(max(-1.0, min(1.0, s)))


def _level_rear_angle(h: float, g: RobotGeometry, clearance: float) -> float:
    """Rear flipper angle lifting the rear axle to h + r + clearance with the body level (tip on the ground)."""
    s = (h + g.wheel_radius + clearance - g.flipper_tip_radius) / g.flipper_length
    return -math.asin(max(-1.0, min(1.0, s)))


def _pitch_on_edge(h: float, rear: float, g: RobotGeometry) -> float:
    """theta1 with the rear flipper tip on the ground and the front axle at h + r (bisection; see docstring)."""
    L, r, rt, lf = g.main_axle_distance, g.wheel_radius, g.flipper_tip_radius, g.flipper_length

    def f(th: float) -> float:
        return rt + lf * math.sin(th - rear) + L * math.sin(th) - (h + r)

    lo, hi = 0.0, math.radians(60.0)
    if f(lo) >= 0:
        return 0.0
    for _ in range(60):
        mid = (lo + hi) / 2
        if f(mid) < 0:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2


def _duration(
    cfg: CrossingConfig,
    drive: float,
    d_front: float,
    d_rear: float,
    drive_window: tuple[float, float],
    flipper_window: tuple[float, float],
) -> float:
    t_drive = abs(drive) / cfg.drive_speed / max(1e-9, drive_window[1] - drive_window[0])
    t_flip = (
        max(abs(d_front), abs(d_rear)) / cfg.flipper_rate / max(1e-9, flipper_window[1] - flipper_window[0])
    )
    t = max(cfg.min_phase, t_drive, t_flip)
    return math.ceil(t * cfg.sample_rate - 1e-9) / cfg.sample_rate  # whole timeline samples


class _Builder:
    """Accumulates steps, tracking the commanded flipper angles and base x (to compute durations and drives)."""

    def __init__(self, g: RobotGeometry, cfg: CrossingConfig, texts: dict[str, str]):
        self.g, self.cfg, self.texts = g, cfg, texts
        self.front = self.rear = g.flipper_home
        self.x = 0.0
        self.steps: list[Step] = []

    def add(
        self,
        label: str,
        *,
        front: float | None = None,
        rear: float | None = None,
        to_x: float | None = None,
        drive_window: tuple[float, float] = (0.0, 1.0),
        flipper_window: tuple[float, float] = (0.0, 1.0),
        front_contact: bool = False,
        rear_contact: bool = False,
    ) -> None:
        f = self.front if front is None else front
        r = self.rear if rear is None else rear
        for name, v in (("front", f), ("rear", r)):
            if not self.g.flipper_lower <= v <= self.g.flipper_upper:
                raise ValueError(
                    f"step {label}: {name} flipper target {math.degrees(v):.1f} deg is outside "
                    "the joint limits"
                )
        drive = 0.0 if to_x is None else max(0.0, to_x - self.x)
        df = 0.0 if front_contact else f - self.front
        dr = 0.0 if rear_contact else r - self.rear
        dur = _duration(self.cfg, drive, df, dr, drive_window, flipper_window)
        self.steps.append(
            Step(
                label,
                self.texts[label],
                f,
                r,
                drive,
                dur,
                drive_window,
                flipper_window,
                front_contact,
                rear_contact,
            )
        )
        self.front = self.front if front_contact else f
        self.rear = self.rear if rear_contact else r
        self.x += drive


def _retract_window(b: _Builder, x_end: float, x_edge: float) -> tuple[float, float]:
    """Flipper window for the final drive: retract while the rear axle moves from x_edge-0.08 to x_edge+0.02."""
    g = b.g
    span = max(1e-9, x_end - b.x)
    ra0 = b.x - g.main_axle_distance / 2  # rear axle x now (body level)
    lo = (x_edge - 0.08 - ra0) / span
    hi = (x_edge + 0.02 - ra0) / span
    lo = min(max(lo, 0.0), 0.9)
    return (lo, min(max(hi, lo + 0.05), 1.0))


def strategy_steps(
    strategy: str, scene: Scene, g: RobotGeometry, cfg: CrossingConfig | None = None
) -> tuple[Step, ...]:
    """The steps of ``strategy`` ("strategy-1" or "strategy-2") for `scene`, ending on top of the step, followed
    by the descent D1-D9 when the step top has a finite length."""
    cfg = cfg or CrossingConfig()
    h = check_height(scene.height)
    L, r = g.main_axle_distance, g.wheel_radius
    beta = g.belt_angle
    xs = scene.x_step
    home = g.flipper_home
    phi_b = _front_on_edge_angle(h, g)
    d_b = g.flipper_length * math.cos(phi_b)
    rear_b = -beta - cfg.press_angle
    theta_c = _pitch_on_edge(h, rear_b, g)
    front_c = -beta - theta_c
    rear_lvl = _level_rear_angle(h, g, cfg.rear_clearance)
    x_cog_past = xs + cfg.cog_clearance - g.cog_x  # base x with the CoG cog_clearance past the face (level)
    x_on_top = xs + r + cfg.end_margin + L / 2  # base x with the rear wheel end_margin past the edge

    if strategy == "strategy-1":
        b = _Builder(g, cfg, STRATEGY_1_TEXT)
        b.add("a", front=cfg.raise_angle, to_x=xs - d_b - L / 2, flipper_window=(0.0, 0.3))
        b.add("b", front=phi_b, rear=rear_b)
        b.add("c", front=front_c)
        b.add("d", to_x=xs - (L / 2) * math.cos(theta_c))
        b.add("e", front=front_c - cfg.press_angle)
        b.add(
            "f", to_x=x_cog_past, front=g.flipper_lower, front_contact=True, rear=rear_lvl, rear_contact=True
        )
        b.add("g", front=home, rear=rear_lvl)
        b.add("h", front=home, rear=home, to_x=x_on_top, flipper_window=_retract_window(b, x_on_top, xs))
    elif strategy == "strategy-2":
        b = _Builder(g, cfg, STRATEGY_2_TEXT)
        b.add("a", front=cfg.raise_angle, to_x=xs - d_b - L / 2, flipper_window=(0.0, 0.3))
        b.add("b", front=phi_b, rear=rear_b)
        b.add("c", front=front_c)
        b.add("d", front=-beta, rear=rear_lvl)
        b.add("e", to_x=xs - L / 2)
        b.add("f", front=-beta - cfg.press_angle)
        b.add("g", to_x=x_cog_past, front=g.flipper_lower, front_contact=True)
        b.add("h", front=home)
        b.add("i", front=home, rear=home, to_x=x_on_top, flipper_window=_retract_window(b, x_on_top, xs))
    else:
        raise ValueError(f"unknown strategy {strategy!r}; expected strategy-1 or strategy-2")

    if math.isfinite(scene.length):
        _add_descent(b, scene)
    return tuple(b.steps)


def _rear_support_angle(g: RobotGeometry, scene: Scene, x_rear_axle: float, H: float) -> float:
    """Rear flipper angle at which, with the body level at axle height H, the rear flipper just touches the
    terrain (bisection on the simulator's exact gap; the gap shrinks as the tip is lowered)."""
    x = x_rear_axle + g.main_axle_distance / 2

    def gap(angle: float) -> float:
        return float(part_gaps(g, scene, x, H, 0.0, g.flipper_home, angle)[2])

    lo, hi = -g.belt_angle - math.radians(20), math.radians(85)
    if gap(lo) > 0:
        return lo
    for _ in range(40):
        mid = (lo + hi) / 2
        if gap(mid) > 0:
            hi = mid
        else:
            lo = mid
    return hi


def _add_descent(b: _Builder, scene: Scene) -> None:
    """Steps D1-D9: off the far edge at x_far, from the level pose on top (beyond the paper).

    The front flipper goes down to the lower ground first (D2, like the rear flipper of strategy 2 in
    reverse); the rear flipper then carries the rear over the edge, its belt on the edge, and the body is
    lowered level in three keyframes: with the axles at height H the front flipper tip stands on the lower
    ground (phi_f = -asin((H - r_t)/l_f)) and the rear flipper just touches the edge (found by bisection on
    the simulator's gap), ending with the rear flipper tip on the edge as in climbing step (b).
    """
    g, cfg = b.g, b.cfg
    b.texts = {**b.texts, **DESCENT_TEXT}
    L, r, rt, lf = g.main_axle_distance, g.wheel_radius, g.flipper_tip_radius, g.flipper_length
    h, xe = scene.height, scene.x_far
    home = g.flipper_home

    def front_at(H: float) -> float:
        return -math.asin(max(-1.0, min(1.0, (H - rt) / lf)))

    x_ra = xe + lf * math.cos(_front_on_edge_angle(h, g))  # rear axle where the rear tip ends on the edge
    b.add("D1", front=home, rear=home, to_x=xe + rt + 0.02 - L / 2)
    b.add("D2", front=front_at(h + r) - cfg.press_angle)
    b.add("D3", to_x=xe - 0.06 + L / 2)
    b.add("D4", rear=-g.belt_angle - cfg.press_angle)
    b.add("D5", to_x=x_ra + L / 2)
    for label, k in (("D6", 1), ("D7", 2), ("D8", 3)):
        H = h + r - k * h / 3
        b.add(
            label,
            front=front_at(H) - (cfg.press_angle if k < 3 else 0.0),
            rear=_rear_support_angle(g, scene, x_ra, H) - (cfg.press_angle if k < 3 else 0.0),
        )
    rear_clear = b.rear
    ra0 = b.x - L / 2
    start = (xe + rt + 0.03 + lf * math.cos(rear_clear) - ra0) / 0.5
    b.add("D9", front=home, rear=home, to_x=b.x + 0.5, flipper_window=(min(max(start, 0.0), 0.9), 1.0))
