"""A minimal client of viser's websocket protocol, for tests and benchmarks (no browser).

It connects as a browser tab does (subprotocol ``viser-v<version>``), counts the bytes the server sends it,
decodes the server's frames (16-byte header, zstd-compressed msgpack ``{"messages": [...]}``, then raw
binary buffers) and sends client messages (one msgpack-encoded message per frame), for example the parts of
a file upload exactly as the browser's upload button sends them (512 KiB parts).
"""

from __future__ import annotations

import threading
import time
import uuid as uuidlib
from collections.abc import Callable
from typing import Any

import msgspec
import viser
import zstandard
from viser import _messages as vm
from websockets.sync.client import connect

#: The browser's part size (viser's UploadButton.tsx).
PART_SIZE = 512 * 1024


class ViserWsClient:
    """One websocket connection to a viser server; a thread receives, decodes and counts the frames."""

    def __init__(self, port: int, host: str = "127.0.0.1", token: str | None = None):
        # As the dashboard's own page: its Origin (app/dashboard/security.py refuses any other), and the
        # start's token when the server asks for one.
        query = f"/?token={token}" if token else "/"
        self.ws = connect(
            f"ws://{host}:{port}{query}",
            origin=f"http://{host}:{port}",  # type: ignore[arg-type]
            subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
            max_size=None,
            open_timeout=20,
        )
        self.bytes_received = 0
        self.frames = 0
        self.last_frame_at = 0.0  # time.perf_counter() when the latest frame arrived (benchmarks)
        self.messages: list[dict[str, Any]] = []
        self._cond = threading.Condition()
        self._closed = False
        self._zstd = zstandard.ZstdDecompressor()
        self._thread = threading.Thread(target=self._recv_loop, daemon=True, name="viser-ws-client")
        self._thread.start()
        # viser registers a client (and sends it per-client messages) once its first camera message arrives
        self.send(
            vm.ViewerCameraMessage(
                wxyz=(1.0, 0.0, 0.0, 0.0),
                position=(0.0, 0.0, 10.0),
                fov=0.9,
                near=0.01,
                far=1000.0,
                image_height=720,
                image_width=1280,
                look_at=(0.0, 0.0, 0.0),
                up_direction=(0.0, 0.0, 1.0),
            )
        )

    def _recv_loop(self) -> None:
        try:
            for raw in self.ws:
                assert isinstance(raw, bytes)
                n_inner = int.from_bytes(raw[0:8], "little")
                n_comp = int.from_bytes(raw[8:16], "little")
                inner = self._zstd.decompress(raw[16 : 16 + n_comp], max_output_size=n_inner)
                msgs = msgspec.msgpack.decode(inner)["messages"]
                with self._cond:
                    self.bytes_received += len(raw)
                    self.frames += 1
                    self.last_frame_at = time.perf_counter()
                    # keep the small messages only (the scene's binary payloads are counted, not kept)
                    self.messages.extend(
                        {
                            k: v
                            for k, v in m.items()
                            if k
                            in (
                                "type",
                                "transfer_uuid",
                                "transferred_bytes",
                                "total_bytes",
                                "uuid",
                                "props",
                                "name",
                            )
                        }
                        for m in msgs
                    )
                    self._cond.notify_all()
        except Exception:
            pass
        finally:
            with self._cond:
                self._closed = True
                self._cond.notify_all()

    def wait_for(self, pred: Callable[[dict[str, Any]], bool], timeout: float = 20.0) -> dict[str, Any]:
        """The first received message (from the start) that satisfies `pred`; TimeoutError otherwise."""
        end = time.monotonic() + timeout
        with self._cond:
            while True:
                for m in self.messages:
                    if pred(m):
                        return m
                left = end - time.monotonic()
                if left <= 0 or self._closed:
                    raise TimeoutError("no such message from the server")
                self._cond.wait(left)

    def quiet(self, seconds: float = 0.5, timeout: float = 60.0) -> int:
        """Wait until no frame has arrived for `seconds`; returns the bytes received so far."""
        end = time.monotonic() + timeout
        last = -1
        while time.monotonic() < end:
            with self._cond:
                n = self.frames
            if n == last:
                break
            last = n
            time.sleep(seconds)
        return self.bytes_received

    def send(self, message: vm.Message) -> None:
        self.ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))

    def start_upload(self, component: str, filename: str, size: int, part_count: int | None = None) -> str:
        transfer = str(uuidlib.uuid4())
        self.send(
            vm.FileTransferStartUpload(
                source_component_uuid=component,
                transfer_uuid=transfer,
                filename=filename,
                mime_type="application/octet-stream",
                part_count=-(-size // PART_SIZE) if part_count is None else part_count,
                size_bytes=size,
            )
        )
        return transfer

    def send_part(self, component: str, transfer: str, index: int, content: bytes) -> None:
        self.send(
            vm.FileTransferPart(
                source_component_uuid=component, transfer_uuid=transfer, part_index=index, content=content
            )
        )

    def upload(self, component: str, filename: str, data: bytes) -> str:
        """Send a whole file as the browser does: the start message, then every 512 KiB part."""
        transfer = self.start_upload(component, filename, len(data))
        for i in range(0, len(data), PART_SIZE):
            self.send_part(component, transfer, i // PART_SIZE, data[i : i + PART_SIZE])
        return transfer

    def acks(self, transfer: str | None = None) -> list[dict[str, Any]]:
        with self._cond:
            return [
                m
                for m in self.messages
                if m["type"] == "FileTransferPartAck" and (transfer is None or m["transfer_uuid"] == transfer)
            ]

    def close(self) -> None:
        self.ws.close()
        self._thread.join(10)
