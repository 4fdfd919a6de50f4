"""The browser tests' own guard: without Chromium they fail with a clear message; they are never skipped."""

from __future__ import annotations

import pytest

from tests.browser import conftest


def test_a_missing_chromium_fails_with_a_clear_message(monkeypatch):
    monkeypatch.setattr(conftest.shutil, "which", lambda name: None)
    monkeypatch.setattr(conftest.Path, "exists", lambda self: False)
    with pytest.raises(pytest.fail.Exception, match="system Chromium"):
        conftest.chromium_path()


def test_projection_round_trips_with_the_click_ray():
    # world_to_screen (used to click cells) against the dashboard's own ray_to_cell: a camera looking
    # straight down at (2, 3) from 10 m; the screen centre is the point under the camera.
    import math

    import numpy as np

    from app.dashboard.geometry import ray_to_cell

    wxyz = np.array([0.0, 1.0, 0.0, 0.0])  # OpenCV camera: z forward = world -z, y down = world -y
    u, v = conftest.world_to_screen(
        np.array([2.0, 3.0, 10.0]), wxyz, math.radians(50), 1.5, np.array([2.0, 3.0, 0])
    )
    assert (u, v) == pytest.approx((0.5, 0.5))
    u, v = conftest.world_to_screen(
        np.array([2.0, 3.0, 10.0]), wxyz, math.radians(50), 1.5, np.array([3.0, 3.0, 0])
    )
    assert u > 0.5 and v == pytest.approx(0.5)  # +x world is to the right on the screen
    u, v = conftest.world_to_screen(
        np.array([2.0, 3.0, 10.0]), wxyz, math.radians(50), 1.5, np.array([2.0, 4.0, 0])
    )
    assert v < 0.5  # +y world is up on the screen
    assert ray_to_cell((2.0, 3.0, 10.0), (0.0, 0.0, -1.0), 10, 10, 1.0) == (2, 3)
