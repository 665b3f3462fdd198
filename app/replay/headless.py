"""A headless viser client: connects to a replay server like a browser tab, without a browser.

It opens the websocket with viser's version subprotocol, sends the camera message a browser
sends first (viser counts a client as connected only after it), and drains what the server
sends in a background thread, noting the message types and scene node names it gets. Tests and the
benchmark use it to create real per-client scenes through the real websocket path.
"""

from __future__ import annotations

import threading
from collections import Counter
from typing import Any

import msgspec
import viser
import websockets.sync.client
import zstandard
from viser import _messages


class HeadlessClient:
    """A websocket client that stands in for one browser tab."""

    def __init__(self, url: str, headers: dict[str, str] | None = None) -> None:
        self._ws = websockets.sync.client.connect(
            url,
            subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
            max_size=None,
            compression=None,
            additional_headers=headers,  # e.g. a browser's Origin, to test the gate
        )
        self.close_code: int | None = None  # set when the server closed the connection
        self.close_reason = ""
        hello = _messages.ViewerCameraMessage(
            wxyz=(1.0, 0.0, 0.0, 0.0),
            position=(0.0, -10.0, 10.0),
            fov=1.0,
            near=0.01,
            far=1000.0,
            image_height=720,
            image_width=1280,
            look_at=(0.0, 0.0, 0.0),
            up_direction=(0.0, 0.0, 1.0),
        )
        self._ws.send(msgspec.msgpack.encode(hello.as_serializable_dict()))
        self.bytes_received = 0
        self.messages_received = 0
        self.types: Counter[str] = Counter()  # viser message types received, e.g. MeshMessage
        self.names: set[str] = set()  # scene node and GUI names the messages carried
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._drain, daemon=True)
        self._thread.start()

    def _drain(self) -> None:
        try:
            for raw in self._ws:
                # Counted, not decoded: decoding every payload would slow the drain down.
                self.bytes_received += len(raw)
                self.messages_received += 1
                if isinstance(raw, bytes):
                    self._note(raw)
        except websockets.exceptions.ConnectionClosed as closed:
            if closed.rcvd is not None:
                self.close_code, self.close_reason = closed.rcvd.code, closed.rcvd.reason
            return
        if self._ws.close_code is not None:
            self.close_code, self.close_reason = self._ws.close_code, self._ws.close_reason or ""

    def _note(self, raw: bytes) -> None:
        # viser 1.x frame: [u64 msgpack size][u64 compressed size][zstd msgpack][binary arrays];
        # only the small msgpack part is decoded (types and names), never the arrays.
        size = int.from_bytes(raw[0:8], "little")
        compressed = int.from_bytes(raw[8:16], "little")
        meta = zstandard.ZstdDecompressor().decompress(raw[16 : 16 + compressed], size)
        messages = msgspec.msgpack.decode(meta).get("messages", ())
        with self._lock:
            for m in messages:
                self.types[str(m.get("type"))] += 1
                name = m.get("name")
                if isinstance(name, str):
                    self.names.add(name)

    def saw(self, name: str) -> bool:
        """Whether a message about this scene node (e.g. ``/run/track``) has arrived."""
        with self._lock:
            return name in self.names

    def send(self, message: _messages.Message) -> None:
        """Send a message as the browser would (e.g. a GUI update)."""
        self._ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))

    def set_gui_value(self, handle: Any, value: Any) -> None:
        """Change a GUI control as a user in the browser would."""
        self.send(_messages.GuiUpdateMessage(handle._impl.uuid, {"value": value}))

    def close(self) -> None:
        """Close the connection."""
        self._ws.close()
        self._thread.join(timeout=2.0)
