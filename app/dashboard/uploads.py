"""File uploads from the browser, limited while the parts arrive and private to the uploading tab.

viser 1.1.1 receives an upload as one ``FileTransferStartUpload`` message (file name, ``size_bytes`` and
``part_count``: the browser sends 512 KiB parts) followed by ``FileTransferPart`` messages. Its handlers in
``GuiApi`` (``_handle_file_transfer_start`` / ``_handle_file_transfer_part``) keep every part in
``GuiApi._current_file_upload_states[transfer_uuid]["parts"]`` until the last one arrives, and only then
call the button's ``on_upload`` callback with the whole file: a size limit checked in the callback comes
after the whole file is in memory. They also send each part's acknowledgement (``FileTransferPartAck``)
with ``queue_message`` on the server, which broadcasts it to every tab *and* keeps it in the persistent
buffer that is replayed to tabs opened later. A browser tab shows the upload button as busy while the last
acknowledgement it saw says fewer bytes than the total, so a tab closed mid-upload left *Upload map*
disabled in every tab, new ones included, until the server restarted.

`UploadGuard` replaces those two handlers on the server's websocket interface (no change to viser itself)
with handlers that

- refuse an upload whose declared size is over its button's limit at its first message, and one whose
  received bytes exceed the limit or the declared size as its parts arrive: the buffered parts are dropped
  at once and the rest of that transfer's parts are ignored;
- send each acknowledgement to the uploading client only (its own, non-persistent message buffer), so
  other tabs and later tabs never see another tab's upload;
- keep the transfer in viser's own ``_current_file_upload_states`` (with its owner), so viser's disconnect
  handler still drops a closed tab's partial upload, and viser's ``_finish_file_upload`` still assembles a
  complete one and calls the ``on_upload`` callbacks.

A refused upload ends in the uploading tab (a final acknowledgement re-enables its button; viser's
progress notification is removed) and `on_refused(client, message)` gets a one-line reason.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import viser
from viser import _messages as vm

Refused = Callable[[Any, str], None]


class UploadGuard:
    """Per-button upload limits enforced as parts arrive; acknowledgements go to the uploader only."""

    def __init__(self, server: viser.ViserServer, default_limit: int, on_refused: Refused | None = None):
        self.server = server
        self.gui = server.gui
        self.default_limit = int(default_limit)
        self.on_refused = on_refused
        self._limits: dict[str, int] = {}
        self._names: dict[str, str] = {}
        self.refusals = 0  # how many uploads were refused (tests and the benchmark read it)
        self._lock = threading.Lock()
        ws = self.gui._websock_interface
        ws.unregister_handler(vm.FileTransferStartUpload, self.gui._handle_file_transfer_start)
        ws.unregister_handler(vm.FileTransferPart, self.gui._handle_file_transfer_part)
        ws.register_handler(vm.FileTransferStartUpload, self._on_start)
        ws.register_handler(vm.FileTransferPart, self._on_part)

    def limit(self, handle: Any, nbytes: int, what: str = "") -> None:
        """Uploads through `handle` (an upload button) may be at most `nbytes` bytes; `what` names the limit
        in the refusal message (for example ``upload_limit_kb``)."""
        self._limits[handle._impl.uuid] = int(nbytes)
        if what:
            self._names[handle._impl.uuid] = what

    def limit_of(self, component_uuid: str) -> int:
        return self._limits.get(component_uuid, self.default_limit)

    @property
    def in_flight(self) -> int:
        """Transfers being received now (their buffered parts are in memory)."""
        return len(self.gui._current_file_upload_states)

    def buffered_bytes(self) -> int:
        return sum(s["transferred_bytes"] for s in list(self.gui._current_file_upload_states.values()))

    # ------------------------------------------------------------------------------------- handlers
    def _send(self, client_id: int, message: Any) -> bool:
        client = self.server.get_clients().get(client_id)
        if client is None:
            return False
        client._websock_connection.queue_message(message)
        return True

    def _ack(self, client_id: int, source: str, transfer: str, done: int, total: int) -> bool:
        return self._send(
            client_id,
            vm.FileTransferPartAck(
                source_component_uuid=source,
                transfer_uuid=transfer,
                transferred_bytes=done,
                total_bytes=total,
            ),
        )

    def _refuse(self, client_id: int, message: Any, total: int, reason: str) -> None:
        self.gui._current_file_upload_states.pop(message.transfer_uuid, None)  # the parts go now
        with self._lock:
            self.refusals += 1
        # End the transfer in that tab: its button is usable again; viser's "uploaded" note is removed.
        self._ack(client_id, message.source_component_uuid, message.transfer_uuid, total, total)
        self._send(client_id, vm.RemoveNotificationMessage(uuid="upload-" + message.transfer_uuid))
        client = self.server.get_clients().get(client_id)
        if client is not None and self.on_refused is not None:
            self.on_refused(client, reason)

    def _too_large(self, filename: str, component: str, nbytes: int, how: str) -> str:
        lim = self.limit_of(component)
        name = self._names.get(component, "")
        setting = f" ({name})" if name else ""
        # The same words as AppState.upload's refusal, so that a user sees one message for one limit.
        return f"{filename or 'upload'}: {how} {nbytes / 1024:.0f} KiB exceeds the upload limit of {lim // 1024} KiB{setting}"

    def _on_start(self, client_id: Any, message: vm.FileTransferStartUpload) -> None:
        src = message.source_component_uuid
        if src not in self.gui._gui_input_handle_from_uuid:
            return
        lim = self.limit_of(src)
        size = int(message.size_bytes)
        if size < 0 or int(message.part_count) < 0:
            self._refuse(client_id, message, 0, f"{message.filename or 'upload'}: invalid size")
            return
        if size > lim:
            self._refuse(client_id, message, size, self._too_large(message.filename, src, size, "file of"))
            return
        self.gui._current_file_upload_states[message.transfer_uuid] = {
            "client_id": client_id,
            "filename": message.filename,
            "mime_type": message.mime_type,
            "part_count": int(message.part_count),
            "parts": {},
            "total_bytes": size,
            "transferred_bytes": 0,
            "lock": threading.Lock(),
        }
        if message.part_count == 0:  # an empty file has no parts: finish now (as viser does)
            self._ack(client_id, src, message.transfer_uuid, 0, 0)
            self.gui._finish_file_upload(client_id, message.transfer_uuid, src)

    def _on_part(self, client_id: Any, message: vm.FileTransferPart) -> None:
        state = self.gui._current_file_upload_states.get(message.transfer_uuid)
        if state is None or state["client_id"] != client_id:
            return  # refused, finished, dropped at a disconnect, or another client's transfer
        total = state["total_bytes"]
        src = message.source_component_uuid or ""
        with state["lock"]:
            if message.part_index in state["parts"] or not (0 <= message.part_index < state["part_count"]):
                return
            got = state["transferred_bytes"] + len(message.content)
            if got > total or got > self.limit_of(src):
                reason = (
                    self._too_large(state["filename"], src, got, "received")
                    if got > self.limit_of(src)
                    else f"{state['filename'] or 'upload'}: received more than the declared {total} bytes"
                )
                refuse = True
            else:
                refuse = False
                state["parts"][message.part_index] = message.content
                state["transferred_bytes"] = got
                done = len(state["parts"]) == state["part_count"]
        if refuse:
            self._refuse(client_id, message, total, reason)
            return
        if not self._ack(client_id, src, message.transfer_uuid, got, total):
            self.gui._current_file_upload_states.pop(message.transfer_uuid, None)  # the client is gone
            return
        if done:
            self.gui._finish_file_upload(client_id, message.transfer_uuid, message.source_component_uuid)
