"""The robot's URDF, generated from `RobotGeometry` (the one source of truth, ``assets/robot.yaml``).

Boxes and cylinders only, so yourdfpy and viser's ``ViserUrdf`` load it without mesh files. The checked-in
``assets/trenchnav_robot.urdf`` is ``build_urdf(load_geometry())``; regenerate it with
``python -m planners.crossing.urdf > assets/trenchnav_robot.urdf`` (a test checks that they are equal).

Frames (URDF convention): x forward, y left, z up. ``base_link`` sits at the *base point* of the crossing
model: the midpoint between the two main axles, at axle height. The side-view simulator's pitch theta1
(nose-up positive) is a rotation of ``base_link`` about -y (`base_pose_matrix`).

Joint sign convention, the same as the simulator's: a flipper angle of 0 stretches the flipper out fore or
aft along the body, and a *positive* angle raises its tip. So the front flipper joints turn about -y (a
forward-pointing link rises for positive angles), the rear ones about +y (a backward-pointing link rises
for positive angles), and ``flipper_joint_config(front, rear)`` passes the simulator's angles unchanged.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from planners.params import ParamError

from .geometry import RobotGeometry, load_geometry

FLIPPERS = ("front_left", "front_right", "rear_left", "rear_right")
ARM_JOINTS = tuple(f"arm_{i}" for i in range(1, 7))

_COLORS = {
    "body": "0.30 0.33 0.36 1",
    "deck": "0.55 0.58 0.60 1",
    "track": "0.08 0.08 0.08 1",
    "wheel": "0.45 0.45 0.48 1",
    "flipper": "0.95 0.55 0.10 1",
    "arm": "0.95 0.80 0.15 1",
    "sensor": "0.12 0.14 0.18 1",
    "lens": "0.20 0.45 0.85 1",
    "target": "0.85 0.10 0.10 1",
}


def joint_names() -> dict[str, str]:
    """Logical name -> URDF joint name, for the 4 flippers and the 6 arm joints."""
    names = {f"{f}_flipper": f"{f}_flipper_joint" for f in FLIPPERS}
    names.update({a: f"{a}_joint" for a in ARM_JOINTS})
    return names


def flipper_joint_config(
    front_rad: float, rear_rad: float, geometry: RobotGeometry | None = None
) -> dict[str, float]:
    """URDF joint angles for the simulator's front and rear flipper angles (left and right move together).

    Both angles are in radians, 0 = stretched out along the body, positive = tip raised; the URDF joints use
    the same convention (see the module docstring), so the values pass through unchanged after a limit check.
    """
    g = geometry or load_geometry()
    out = {}
    for name, v in (("front", front_rad), ("rear", rear_rad)):
        v = float(v)
        if not math.isfinite(v) or not g.flipper_lower - 1e-9 <= v <= g.flipper_upper + 1e-9:
            raise ParamError(
                name,
                f"flipper angle {v!r} rad is outside the joint limits [{g.flipper_lower}, {g.flipper_upper}]",
            )
        for side in ("left", "right"):
            out[f"{name}_{side}_flipper_joint"] = v
    return out


def base_pose_matrix(x: float, z: float, pitch: float) -> np.ndarray:
    """4x4 pose of ``base_link`` for a side-view pose (x forward, z up, pitch nose-up positive), y = 0."""
    c, s = math.cos(pitch), math.sin(pitch)
    return np.array([[c, 0.0, -s, x], [0.0, 1.0, 0.0, 0.0], [s, 0.0, c, z], [0.0, 0.0, 0.0, 1.0]])


def animation_frames(sim, geometry: RobotGeometry | None = None) -> list[dict]:
    """One frame per timeline sample of a `SimResult`, ready to pose the URDF (e.g. viser's ViserUrdf):
    ``{"t", "base": 4x4 base_link pose, "joints": {joint: angle}, "label", "description", "contacts"}``."""
    g = geometry or load_geometry()
    tl = sim.timeline
    frames = []
    for k in range(len(tl)):
        label, desc = sim.phases[tl.phase[k]][:2] if tl.phase[k] < len(sim.phases) else ("", "")
        frames.append(
            {
                "t": float(tl.t[k]),
                "base": base_pose_matrix(float(tl.x[k]), float(tl.z[k]), float(tl.pitch[k])),
                "joints": flipper_joint_config(float(tl.front[k]), float(tl.rear[k]), g),
                "label": label,
                "description": desc,
                "contacts": tl.contacts[k],
            }
        )
    return frames


# ---------------------------------------------------------------------------------------------------------
def _f(v: float) -> str:
    return f"{v:.6g}"


def _xyz(*v: float) -> str:
    return " ".join(_f(a) for a in v)


def _visual(name: str, geometry: str, color: str, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> str:
    return (
        f'    <visual name="{name}">\n      <origin xyz="{_xyz(*xyz)}" rpy="{_xyz(*rpy)}"/>\n'
        f'      <geometry>{geometry}</geometry>\n      <material name="{color}"/>\n    </visual>\n'
    )


def _link(name: str, visuals: str) -> str:
    """A link whose visual names are prefixed with the link name (viser needs scene-wide unique names)."""
    return (
        f'  <link name="{name}">\n'
        + visuals.replace('<visual name="', f'<visual name="{name}_')
        + "  </link>\n"
    )


def _box(sx: float, sy: float, sz: float) -> str:
    return f'<box size="{_xyz(sx, sy, sz)}"/>'


def _cyl(radius: float, length: float) -> str:
    return f'<cylinder radius="{_f(radius)}" length="{_f(length)}"/>'


def _wheel(name: str, x: float, radius: float, width: float, color: str = "wheel", y: float = 0.0) -> str:
    """A cylinder whose axis is the lateral (y) axis."""
    return _visual(name, _cyl(radius, width), color, (x, y, 0.0), (math.pi / 2, 0.0, 0.0))


def _run(
    name: str, p: tuple[float, float], q: tuple[float, float], width: float, thick: float, color: str
) -> str:
    """A thin box from p to q in the link's x-z plane (a belt run)."""
    dx, dz = q[0] - p[0], q[1] - p[1]
    length = math.hypot(dx, dz)
    pitch = -math.atan2(dz, dx)  # URDF pitch turns +x toward -z
    return _visual(
        name,
        _box(length, width, thick),
        color,
        ((p[0] + q[0]) / 2, 0.0, (p[1] + q[1]) / 2),
        (0.0, pitch, 0.0),
    )


def _flipper_visuals(g: RobotGeometry, direction: float) -> str:
    """Base pulley, tip wheel and the two tapered belt runs; direction +1 points forward, -1 backward."""
    r, rt, lf, w = g.wheel_radius, g.flipper_tip_radius, g.flipper_length, g.flipper_width
    sb, cb = (r - rt) / lf, math.sqrt(1 - ((r - rt) / lf) ** 2)
    out = _wheel("pulley", 0.0, r * 0.92, w * 0.8) + _wheel("tip_wheel", direction * lf, rt, w)
    for label, sgn in (("lower_belt", -1.0), ("upper_belt", 1.0)):
        m = (direction * sb, sgn * cb)  # tangent-point direction (outer tangent of the two circles)
        p = (r * m[0], r * m[1])
        q = (direction * lf + rt * m[0], rt * m[1])
        out += _run(label, p, q, w, 0.012, "track")
    out += _run("side_plate", (0.0, 0.0), (direction * lf, 0.0), w * 0.3, 2 * rt, "flipper")
    return out


def build_urdf(geometry: RobotGeometry | None = None) -> str:
    """The URDF text of the robot for `geometry` (default: ``assets/robot.yaml``)."""
    g = geometry or load_geometry()
    L, r = g.main_axle_distance, g.wheel_radius
    deck = g.deck_height
    out = [
        '<?xml version="1.0"?>\n',
        "<!-- Generated by planners/crossing/urdf.py from assets/robot.yaml; do not edit by hand. -->\n",
        '<robot name="trenchnav_inspection_robot">\n',
    ]
    for name, rgba in _COLORS.items():
        out.append(f'  <material name="{name}"><color rgba="{rgba}"/></material>\n')

    # ---- base_link: chassis, deck, laser-tracker target post ----
    base = [_visual("chassis", _box(L, g.body_width, g.body_height), "body", (0.0, 0.0, 0.03))]
    base.append(
        _visual(
            "deck", _box(L + 0.06, g.body_width + 2 * g.track_width, 0.012), "deck", (0.0, 0.0, deck + 0.006)
        )
    )
    post = g.tracker_target_height - deck
    base.append(_visual("tracker_post", _cyl(0.008, post), "deck", (-L / 2, 0.0, deck + post / 2)))
    base.append(_visual("tracker_target", _cyl(0.02, 0.03), "target", (-L / 2, 0.0, g.tracker_target_height)))
    base.append(
        f'    <inertial>\n      <origin xyz="{_xyz(g.cog_x, 0.0, g.cog_z)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_f(g.mass)}"/>\n'
        f'      <inertia ixx="{_f(g.mass * (g.body_width**2 + 0.09) / 12)}" ixy="0" ixz="0" '
        f'iyy="{_f(g.mass * (L**2 + 0.09) / 12)}" iyz="0" '
        f'izz="{_f(g.mass * (L**2 + g.body_width**2) / 12)}"/>\n    </inertial>\n'
    )
    out.append(_link("base_link", "".join(base)))

    # ---- main tracks: two wheels, the upper and lower belt runs, a side plate ----
    for side, s in (("left", 1.0), ("right", -1.0)):
        y = s * (g.body_width / 2 + g.track_width / 2)
        out.append(
            _link(
                f"{side}_track",
                "".join(
                    [
                        _wheel("rear_wheel", -L / 2, r * 0.92, g.track_width * 0.9),
                        _wheel("front_wheel", L / 2, r * 0.92, g.track_width * 0.9),
                        _run(
                            "lower_belt",
                            (-L / 2, -r + 0.006),
                            (L / 2, -r + 0.006),
                            g.track_width,
                            0.012,
                            "track",
                        ),
                        _run(
                            "upper_belt",
                            (-L / 2, r - 0.006),
                            (L / 2, r - 0.006),
                            g.track_width,
                            0.012,
                            "track",
                        ),
                        _visual(
                            "side_plate", _box(L, 0.01, 1.2 * r), "body", (0.0, s * g.track_width * 0.45, 0.0)
                        ),
                    ]
                ),
            )
        )
        out.append(
            f'  <joint name="{side}_track_mount" type="fixed">\n    <parent link="base_link"/>\n'
            f'    <child link="{side}_track"/>\n    <origin xyz="{_xyz(0.0, y, 0.0)}" rpy="0 0 0"/>\n'
            "  </joint>\n"
        )

    # ---- four flippers, revolute about the lateral axis, pivoting on the main axles ----
    for name in FLIPPERS:
        end, side = name.split("_")
        s = 1.0 if side == "left" else -1.0
        y = s * (g.body_width / 2 + g.track_width + g.flipper_width / 2 + 0.005)
        x = L / 2 if end == "front" else -L / 2
        direction = 1.0 if end == "front" else -1.0
        axis = "0 -1 0" if end == "front" else "0 1 0"
        out.append(_link(f"{name}_flipper", _flipper_visuals(g, direction)))
        out.append(
            f'  <joint name="{name}_flipper_joint" type="revolute">\n    <parent link="base_link"/>\n'
            f'    <child link="{name}_flipper"/>\n    <origin xyz="{_xyz(x, y, 0.0)}" rpy="0 0 0"/>\n'
            f'    <axis xyz="{axis}"/>\n'
            f'    <limit lower="{_f(g.flipper_lower)}" upper="{_f(g.flipper_upper)}" effort="200" '
            'velocity="1.0"/>\n  </joint>\n'
        )

    # ---- six-DOF arm on the deck, camera head on the flange ----
    arm = [  # (joint, axis, limit, joint origin z in the parent link, link visual)
        (
            "arm_1",
            "0 0 1",
            g.arm_joint_limit,
            deck + 0.012,
            _visual("column", _cyl(0.05, g.arm_base_height), "arm", (0, 0, g.arm_base_height / 2)),
        ),
        (
            "arm_2",
            "0 1 0",
            g.arm_pitch_limit,
            g.arm_base_height,
            _visual("upper_arm", _box(0.06, 0.07, g.arm_upper_length), "arm", (0, 0, g.arm_upper_length / 2))
            + _visual("shoulder", _cyl(0.045, 0.09), "arm", (0, 0, 0), (math.pi / 2, 0, 0)),
        ),
        (
            "arm_3",
            "0 1 0",
            g.arm_pitch_limit,
            g.arm_upper_length,
            _visual("forearm_a", _cyl(0.03, g.arm_fore_length / 2), "arm", (0, 0, g.arm_fore_length / 4))
            + _visual("elbow", _cyl(0.04, 0.08), "arm", (0, 0, 0), (math.pi / 2, 0, 0)),
        ),
        (
            "arm_4",
            "0 0 1",
            g.arm_joint_limit,
            g.arm_fore_length / 2,
            _visual("forearm_b", _cyl(0.028, g.arm_fore_length / 2), "arm", (0, 0, g.arm_fore_length / 4)),
        ),
        (
            "arm_5",
            "0 1 0",
            g.arm_pitch_limit,
            g.arm_fore_length / 2,
            _visual("wrist", _box(0.05, 0.05, g.arm_wrist_length), "arm", (0, 0, g.arm_wrist_length / 2)),
        ),
        (
            "arm_6",
            "0 0 1",
            g.arm_joint_limit,
            g.arm_wrist_length,
            _visual("housing", _box(0.10, 0.16, 0.08), "sensor", (0.0, 0.0, 0.04))
            + _visual("visible_lens", _cyl(0.02, 0.02), "lens", (0.055, 0.04, 0.04), (0, math.pi / 2, 0))
            + _visual("infrared_lens", _cyl(0.025, 0.02), "lens", (0.055, -0.04, 0.04), (0, math.pi / 2, 0)),
        ),
    ]
    parent = "base_link"
    for i, (jn, axis, lim, oz, vis) in enumerate(arm):
        link = f"{jn}_link" if jn != "arm_6" else "camera_head"
        ox = g.arm_mount_x if i == 0 else 0.0
        out.append(_link(link, vis))
        out.append(
            f'  <joint name="{jn}_joint" type="revolute">\n    <parent link="{parent}"/>\n'
            f'    <child link="{link}"/>\n    <origin xyz="{_xyz(ox, 0.0, oz)}" rpy="0 0 0"/>\n'
            f'    <axis xyz="{axis}"/>\n    <limit lower="{_f(-lim)}" upper="{_f(lim)}" effort="50" '
            'velocity="1.5"/>\n  </joint>\n'
        )
        parent = link

    # ---- 32-line lidar on a mast at the rear of the deck ----
    out.append(
        _link(
            "lidar",
            _visual(
                "mast", _cyl(0.015, g.lidar_height - 0.035), "deck", (0, 0, -(g.lidar_height - 0.035) / 2)
            )
            + _visual("head", _cyl(0.05, 0.07), "sensor"),
        )
    )
    out.append(
        '  <joint name="lidar_mount" type="fixed">\n    <parent link="base_link"/>\n'
        f'    <child link="lidar"/>\n    <origin xyz="{_xyz(g.lidar_x, 0.0, deck + g.lidar_height)}" '
        'rpy="0 0 0"/>\n  </joint>\n'
    )
    out.append("</robot>\n")
    return "".join(out)


if __name__ == "__main__":
    sys.stdout.write(build_urdf())
