"""Browser-test fixtures: a dashboard on a free 127.0.0.1 port and the system Chromium driven by Playwright.

A missing Chromium FAILS the tests with a clear message (it is installed by `.ci/run`); nothing is skipped.
Screenshots go to artifacts/browser/ (gitignored)."""

from __future__ import annotations

import contextlib
import math
import secrets
import shutil
import socket
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from app.dashboard import geometry as geo
from app.dashboard.panels.map import UPLOAD_LABEL
from app.dashboard.server import create_dashboard
from planners.grid import Cell, GridMap

REPO = Path(__file__).resolve().parents[2]
ARTIFACTS = REPO / "artifacts" / "browser"
CHROMIUM_ARGS = [
    "--enable-unsafe-swiftshader",
    "--use-gl=angle",
    "--use-angle=swiftshader",  # WebGL without a GPU
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-default-apps",
]
VIEWPORT = {"width": 1400, "height": 900}
#: Pages that outlive a test: each module's shared page (`Live.shared`). Every other page is closed after its
#: test (`close_pages_after_each_test`).
KEPT_PAGES: list = []


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def chromium_path() -> str:
    path = shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(path).exists():
        pytest.fail(
            "the browser tests need the system Chromium (Debian package `chromium`, installed by .ci/run); "
            "`chromium` is not on PATH and /usr/bin/chromium does not exist",
            pytrace=False,
        )
    return path


def browser_test_map() -> GridMap:
    """A 20x20 map with a wall that forces both planners around it (hand-made, independent of maps/)."""
    cells = np.zeros((20, 20), dtype=np.uint8)
    cells[4:16, 9] = Cell.OBSTACLE
    cells[10, 3:7] = Cell.OBSTACLE
    return GridMap(cells=cells, resolution=1.0, start=(1, 2), goal=(18, 17), name="browser-test")


@pytest.fixture(scope="session")
def browser():
    from playwright.sync_api import sync_playwright

    exe = chromium_path()
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS, headless=True)
        yield b
        b.close()


class Live:
    """A running dashboard and helpers to drive pages against it."""

    def __init__(self, server, dash, url: str):
        self.server, self.dash, self.url = server, dash, url

    def open(self, browser) -> tuple[object, object]:
        """A new page, connected: returns (page, its viser ClientHandle)."""
        before = set(self.server.get_clients())
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(self.url)
        page.get_by_text(UPLOAD_LABEL, exact=True).first.wait_for(timeout=150_000)  # 2 shared cores
        client = None
        end = time.monotonic() + 30
        while time.monotonic() < end and client is None:
            new = set(self.server.get_clients()) - before
            if new:
                client = self.server.get_clients()[max(new)]
            else:
                time.sleep(0.05)
        assert client is not None, "the page connected no websocket client"
        wait_for(lambda: client.camera is not None and client.camera.aspect > 0)
        # Close the "software WebGL" notification, which covers the top-left of the map.
        for btn in page.locator(".mantine-Notification-closeButton").all():
            with contextlib.suppress(Exception):
                btn.click(timeout=2000)
        return page, client

    def wait_fitted(self, client, timeout: float = 60.0) -> None:
        """Wait until the client's camera shows the whole map from above (`geo.fit_camera` for its canvas),
        as the server sets it for a new tab: until then the page may still show viser's default view, and
        cell positions projected through the camera would not match a screenshot."""
        gm = self.dash.state.gm

        def fitted() -> bool:
            cam = client.camera
            pos, look = geo.fit_camera(
                gm.width, gm.height, gm.resolution, cam.fov, cam.image_width, cam.image_height
            )
            return bool(
                np.allclose(cam.position, pos, atol=1e-3) and np.allclose(cam.look_at, look, atol=1e-3)
            )

        wait_for(fitted, timeout, "the new tab's camera to be fitted to the map")

    def idle(self) -> None:
        """Wait until the paths of the state's current version are drawn, the extra planners' included."""
        wait_for(
            lambda: (
                self.dash.drawn_version == self.dash.state.version
                and self.dash.extras_drawn_version == self.dash.state.version
                and self.dash.worker.wait_idle(0.01)
                and self.dash.extra_worker.wait_idle(0.01)
            ),
            timeout=60,
            what="the plan of the current state to be drawn",
        )

    def screen_xy(self, page, client, cell: tuple[int, int]) -> tuple[float, float]:
        """Page pixel coordinates of a cell's centre, projected through the client's camera."""
        gm = self.dash.state.gm
        p = geo.cell_centre(cell, gm.resolution)
        u, v = world_to_screen(
            np.asarray(client.camera.position),
            np.asarray(client.camera.wxyz),
            client.camera.fov,
            client.camera.aspect,
            p,
        )
        box = main_canvas_box(page)
        return box["x"] + u * box["width"], box["y"] + v * box["height"]

    repo = REPO
    _shared: tuple[object, object] | None = None

    def shared(self, browser) -> tuple[object, object]:
        """The module's one page (opening a page costs seconds with software WebGL), back on the Map tab.
        It stays open from test to test of the module (`close_pages_after_each_test` keeps it) and is closed
        before the module's server stops (`close_shared`)."""
        if self._shared is None or self._shared[0].is_closed():
            self._shared = self.open(browser)
            KEPT_PAGES.append(self._shared[0])
        page, client = self._shared
        for btn in page.locator(".mantine-Notification-closeButton").all():  # earlier tests' notifications
            with contextlib.suppress(Exception):
                btn.click(timeout=1000)
        page.get_by_role("tab", name="Map").click()
        pos = self.dash.reset_camera(client)  # the crossing view moves the camera
        wait_for(lambda: np.allclose(client.camera.position, pos, atol=1e-3), what="the camera to reset")
        return self._shared

    @staticmethod
    def wait_for(pred, timeout: float = 20.0, what: str = "condition") -> None:
        wait_for(pred, timeout, what)

    def close_shared(self) -> None:
        """Close the module's shared page (before its server stops: see `close_pages_after_each_test`)."""
        if self._shared is not None:
            page = self._shared[0]
            if page in KEPT_PAGES:
                KEPT_PAGES.remove(page)
            with contextlib.suppress(Exception):
                page.close()
            self._shared = None

    @staticmethod
    def shot(page, name: str) -> Path:
        return shot(page, name)

    @staticmethod
    def press(button) -> None:
        """Click a panel button the way a user does: bring it to the middle of the panel first. A plain click
        scrolls it just into view, where the panel's sticky tab strip can cover it (seen in CI: "<span>Parameters
        </span> ... intercepts pointer events" on the Playback tab's Pause), and retries until its timeout."""
        button.wait_for(state="visible", timeout=30_000)
        button.evaluate("e => e.scrollIntoView({block: 'center', inline: 'nearest'})")
        button.click(timeout=30_000)

    def click_cell(self, page, client, cell: tuple[int, int]) -> None:
        x, y = self.screen_xy(page, client, cell)
        page.mouse.click(x, y)


def world_to_screen(
    cam_pos: np.ndarray, cam_wxyz: np.ndarray, fov: float, aspect: float, p: np.ndarray
) -> tuple[float, float]:
    """Pinhole projection with viser's camera convention (OpenCV: x right, y down, z forward; vertical fov);
    returns (u, v) in [0, 1] with (0, 0) the top-left corner."""
    w, x, y, z = cam_wxyz
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    pc = r.T @ (np.asarray(p, dtype=float) - cam_pos)
    t = math.tan(fov / 2)
    return 0.5 + pc[0] / pc[2] / (2 * t * aspect), 0.5 + pc[1] / pc[2] / (2 * t)


def main_canvas_box(page) -> dict:
    cs = page.locator("canvas")
    boxes = [cs.nth(i).bounding_box() for i in range(cs.count())]
    boxes = [b for b in boxes if b]
    return max(boxes, key=lambda b: b["width"] * b["height"])


def wait_for(pred, timeout: float = 20.0, what: str = "condition") -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def shot(page, name: str) -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    page.screenshot(path=str(path))
    return path


@pytest.fixture(autouse=True)
def close_pages_after_each_test(request) -> Iterator[None]:
    """Close the pages a test opened, but the module's shared one. A page left open keeps rendering in
    software WebGL: an idle dashboard page costs ~0.35 of a core, and a page whose server has stopped ~1.9
    cores (its reconnect loop and overlay), measured here; left open, they had made the later browser tests
    3-7x slower in the suite than alone."""
    yield
    if "browser" not in request.fixturenames:
        return
    b = request.getfixturevalue("browser")
    for ctx in list(b.contexts):
        for page in list(ctx.pages):
            if page not in KEPT_PAGES:
                with contextlib.suppress(Exception):
                    page.close()


@pytest.fixture(scope="module")
def live(tmp_path_factory) -> Iterator[Live]:
    from app.dashboard.state import DashboardConfig

    port = free_port()
    drafts = tmp_path_factory.mktemp("drafts")
    token = secrets.token_urlsafe(16)  # as `trenchnav serve` does: the page is opened through its token URL
    server, dash = create_dashboard(
        browser_test_map(),
        host="127.0.0.1",
        port=port,
        drafts_dir=drafts,
        config=DashboardConfig(upload_limit_kb=4),
        workspace=tmp_path_factory.mktemp("workspace"),
        token=token,
    )
    assert server.get_port() == port
    lv = Live(server, dash, f"http://127.0.0.1:{port}/?token={token}")
    lv.idle()
    yield lv
    lv.close_shared()  # before the server stops: a page of a stopped server spins (see above)
    dash.close()
    server.stop()
