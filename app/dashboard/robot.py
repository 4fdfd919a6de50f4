"""The robot in the 3-D scene: the URDF of issue 4 when it exists (assets/trenchnav_robot.urdf), through
viser's `ViserUrdf`, under a frame that carries its planar pose. Without the URDF a box-and-tracks stand-in is
drawn, so the dashboard works while the robot model is being built."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import viser

from assets import URDF_NAME, asset_path

URDF_PATH = asset_path(URDF_NAME)  # package data (assets/__init__.py), found in an installed package too


def yaw_pitch_wxyz(yaw: float, pitch: float = 0.0) -> np.ndarray:
    """Quaternion (w, x, y, z) of a rotation by `yaw` about +z, then `pitch` about the body's +y
    (nose up is negative pitch about +y in a right-handed x-forward, z-up body frame)."""
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    # q = q_yaw * q_pitch
    return np.array([cy * cp, -sy * sp, cy * sp, sy * cp])


class Robot:
    """One robot in the scene under `root`: `set_pose(x, y, yaw)` in metres, `set_joints({...})`."""

    def __init__(
        self,
        server: viser.ViserServer,
        root: str,
        colour: tuple[int, int, int],
        *,
        urdf: Path | None = None,
        scale: float = 1.0,
    ):
        self.server, self.root = server, root
        self.frame = server.scene.add_frame(root, show_axes=False)
        path = urdf if urdf is not None else (URDF_PATH if URDF_PATH.exists() else None)
        self.urdf: Any = None
        self.joint_names: tuple[str, ...] = ()
        if path is not None:
            try:
                from viser.extras import ViserUrdf

                self.urdf = ViserUrdf(
                    server,
                    Path(path),
                    scale=scale,
                    root_node_name=f"{root}/urdf",
                    mesh_color_override=tuple(c / 255 for c in colour),
                )
                self.joint_names = tuple(self.urdf.get_actuated_joint_names())
            except Exception as e:  # a broken URDF must not take the dashboard down
                print(f"trenchnav serve: warning: cannot load {path}: {type(e).__name__}: {e}")
                self.urdf = None
        if self.urdf is None:
            s = server.scene
            s.add_box(
                f"{root}/body",
                color=colour,
                dimensions=(0.8 * scale, 0.5 * scale, 0.25 * scale),
                position=(0, 0, 0.2 * scale),
            )
            for side in (-1, 1):
                s.add_box(
                    f"{root}/track{side}",
                    color=(40, 40, 40),
                    dimensions=(0.9 * scale, 0.12 * scale, 0.18 * scale),
                    position=(0, side * 0.3 * scale, 0.09 * scale),
                )
            s.add_box(
                f"{root}/nose",
                color=(250, 250, 250),
                dimensions=(0.12 * scale, 0.2 * scale, 0.08 * scale),
                position=(0.36 * scale, 0, 0.36 * scale),
            )

    def set_pose(self, x: float, y: float, yaw: float, z: float = 0.0, pitch: float = 0.0) -> None:
        self.frame.position = (x, y, z)
        self.frame.wxyz = yaw_pitch_wxyz(yaw, pitch)

    def set_joints(self, values: dict[str, float]) -> None:
        if self.urdf is None or not self.joint_names:
            return
        cfg = np.array([values.get(n, 0.0) for n in self.joint_names], dtype=np.float64)
        self.urdf.update_cfg(cfg)

    def set_visible(self, visible: bool) -> None:
        self.frame.visible = visible

    def remove(self) -> None:
        self.frame.remove()
