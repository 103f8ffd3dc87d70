"""A meshcat window without a server, for writing self-contained pages.

A ``meshcat.Visualizer`` sends its commands to a window; the stock window forwards them over
zmq to a server process, which keeps the scene tree and, asked for ``get_scene``, packs the
tree into a static HTML page. Writing a page needs only that last part, yet starting the
server process costs about a second. :class:`OfflineWindow` runs the server's own command
handler (``ZMQWebSocketBridge.handle_zmq`` of meshcat 0.3.2, unchanged) in this process, on a
bridge object that has no sockets and no web server: the same scene tree, the same page,
byte for byte (``tests/viz/test_playback.py`` compares it with the server's page).

meshcat names every object it creates by a time-based UUID (``uuid.uuid1``), so two pages of
the same scene would differ; inside :func:`numbered_objects` the names count 1, 2, 3, … instead,
and the same scene makes the same page, byte for byte (results are reproducible, and their
manifest's SHA-256 with them).
"""

from __future__ import annotations

import contextlib
import itertools
import threading
import uuid
import warnings
from collections.abc import Iterator
from typing import Any

import meshcat
import meshcat.geometry
import msgpack
import umsgpack

with warnings.catch_warnings():  # meshcat 0.3.2 imports zmq.eventloop.ioloop (deprecated)
    warnings.simplefilter("ignore", DeprecationWarning)
    from meshcat.servers.tree import SceneTree
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

__all__ = ["OfflineWindow", "numbered_objects", "offline_visualizer"]


class _Replies:
    """Stands in for the bridge's zmq reply socket: keeps what the handler sends back."""

    def __init__(self) -> None:
        self.sent: list[bytes] = []

    def send(self, data: bytes) -> None:
        self.sent.append(data)


class OfflineWindow:
    """A meshcat window (``Visualizer(window=...)``) that keeps the scene in memory.

    ``send(command)`` updates the scene tree as the server would; :meth:`get_scene` returns the
    static page of the scene (what ``Visualizer.static_html()`` returns).
    """

    def __init__(self) -> None:
        bridge = ZMQWebSocketBridge.__new__(ZMQWebSocketBridge)  # no sockets, no web server
        bridge.tree = SceneTree()
        bridge.websocket_pool = set()
        bridge.forward_to_websockets = lambda frames: None  # no browser is connected
        self._replies = _Replies()
        bridge.zmq_socket = self._replies
        self._bridge = bridge

    def _handle(self, frames: list[bytes]) -> bytes:
        self._bridge.handle_zmq(frames)
        reply = self._replies.sent.pop()
        if reply.startswith(b"error"):
            raise RuntimeError(f"meshcat: {reply.decode('utf-8', 'replace')}")
        return reply

    def send(self, command: Any) -> None:
        """Apply one meshcat command (``SetObject``, ``SetTransform``, …) to the scene."""
        data = command.lower()
        packed = msgpack.packb(data, default=_ext)  # umsgpack's bytes, 20x faster (C)
        self._handle([data["type"].encode("utf-8"), data["path"].encode("utf-8"), packed])

    def get_scene(self) -> str:
        """The self-contained HTML page of the scene."""
        return self._handle([b"get_scene"]).decode("utf-8")

    def close(self) -> None:
        """Nothing to close (the window holds no socket)."""


def _ext(value: Any) -> msgpack.ExtType:
    """meshcat's typed arrays (``umsgpack.Ext``) as msgpack extension types."""
    if isinstance(value, umsgpack.Ext):
        return msgpack.ExtType(value.type, value.data)
    raise TypeError(f"cannot pack {type(value).__name__}")


def offline_visualizer() -> meshcat.Visualizer:
    """A ``meshcat.Visualizer`` on an :class:`OfflineWindow`."""
    return meshcat.Visualizer(window=OfflineWindow())


class _CountingNames:
    """Stands in for :mod:`uuid` in ``meshcat.geometry``: ``uuid1()`` counts 1, 2, 3, …"""

    def __init__(self) -> None:
        self._next = itertools.count(1)

    def uuid1(self) -> uuid.UUID:
        return uuid.UUID(int=next(self._next))


_NAMING = threading.Lock()


@contextlib.contextmanager
def numbered_objects() -> Iterator[None]:
    """Inside the block, meshcat's objects are named 1, 2, 3, … (as UUIDs) instead of by the
    time of their creation: the same scene gives the same page. One block at a time (a lock)."""
    with _NAMING:
        saved = meshcat.geometry.uuid
        meshcat.geometry.uuid = _CountingNames()
        try:
            yield
        finally:
            meshcat.geometry.uuid = saved
