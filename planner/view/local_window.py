"""A Meshcat window without Meshcat's server: the scene lives in this process.

``meshcat.Visualizer(window=LocalWindow())`` accepts every drawing command (Pinocchio's
``MeshcatVisualizer`` included). The window keeps the scene tree exactly as Meshcat's server
does, writes it as a self-contained static page (:meth:`LocalWindow.static_html`, the viewer's
JavaScript inlined: it works offline, opened as a file) and can serve it live on 127.0.0.1
(:class:`LoopbackServer`) — never on all interfaces, which the stock server does, and with no
unread output pipe that could block it when a browser disconnects.
"""

from __future__ import annotations

import base64
import logging
import threading
from pathlib import Path
from typing import Any

import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

log = logging.getLogger(__name__)

VIEWER_ROOT = Path(str(__import__("meshcat").__file__)).resolve().parent / "viewer" / "dist"
"""Meshcat's bundled viewer (HTML and JavaScript)."""

_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title></head>
<body>
<div id="meshcat-pane"></div>
<script>{js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
window.viewer = viewer;
var commands = [{commands}];
for (var i = 0; i < commands.length; i++) {{
  var bytes = Uint8Array.from(atob(commands[i]),
                              function (c) {{ return c.charCodeAt(0); }});
  viewer.handle_command_bytearray(bytes);
}}
window.stanceplan_commands = commands.length;
</script>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</body>
</html>
"""


class LocalWindow:
    """Drop-in for ``meshcat.visualizer.ViewerWindow``: keeps the scene, serves it locally."""

    def __init__(self) -> None:
        self.tree = SceneTree()
        self.commands = 0
        self.server: LoopbackServer | None = None
        self.web_url = ""

    # The interface meshcat.Visualizer uses -------------------------------------------------
    def send(self, command: Any) -> None:
        """Record one drawing command (and forward it to live browsers)."""
        data = command.lower()
        blob = umsgpack.packb(data)
        path = [p for p in data.get("path", "").split("/") if p]
        kind = data["type"]
        node: Any = find_node(self.tree, path) if kind != "delete" else None
        if kind == "set_transform":
            node.transform = blob
        elif kind == "set_object":
            node.object = blob
            node.properties = []
        elif kind == "set_property":
            node.properties.append(blob)
        elif kind == "set_animation":
            node.animation = blob
        elif kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
        self.commands += 1
        if self.server is not None:
            self.server.broadcast(blob)

    def open(self) -> None:
        """Nothing to open: the URL is printed by the command line."""

    def wait(self) -> None:
        """Return at once (no server-side wait)."""

    def close(self) -> None:
        """Stop the live server, if any."""
        if self.server is not None:
            self.server.stop()
            self.server = None

    def get_scene(self) -> str:
        """The static page (what ``Visualizer.static_html`` returns)."""
        return self.static_html()

    # Scene export ------------------------------------------------------------------------
    def scene_blobs(self) -> list[bytes]:
        """Every command needed to rebuild the scene, in tree order."""
        out: list[bytes] = []
        for node in walk(self.tree):
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
            if node.animation is not None:
                out.append(node.animation)
        return out

    def static_html(self, title: str = "stanceplan") -> str:
        """A self-contained page with the viewer's JavaScript and the whole scene."""
        js = (VIEWER_ROOT / "main.min.js").read_text()
        cmds = ",\n".join('"' + base64.b64encode(b).decode() + '"' for b in self.scene_blobs())
        return _PAGE.format(title=title, js=js, commands=cmds)

    def serve(self, port: int = 0, host: str = "127.0.0.1") -> str:
        """Serve the scene live; returns the URL."""
        self.server = LoopbackServer(self, host, port)
        self.server.start()
        self.web_url = self.server.url
        return self.web_url


class LoopbackServer:
    """Tornado server on a loopback address: the viewer's files, and a websocket that sends
    the scene on connection and every later command. Runs in a background thread."""

    def __init__(self, window: LocalWindow, host: str = "127.0.0.1", port: int = 0):
        if not host.startswith("127.") and host not in ("localhost", "::1"):
            raise ValueError(f"refusing to serve on {host!r}: only loopback addresses")
        self.window = window
        self.host = host
        self.port = port
        self.url = ""
        self._clients: set[Any] = set()
        self._loop: Any = None
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self._server: Any = None

    def start(self) -> None:
        """Start serving (returns once the socket is bound)."""
        self._thread = threading.Thread(target=self._run, name="stanceplan-viewer", daemon=True)
        self._thread.start()
        if not self._ready.wait(10.0):
            raise RuntimeError("the viewer server did not start")

    def _run(self) -> None:
        import asyncio

        import tornado.httpserver
        import tornado.ioloop
        import tornado.netutil
        import tornado.web
        import tornado.websocket

        asyncio.set_event_loop(asyncio.new_event_loop())
        server_self = self

        class Socket(tornado.websocket.WebSocketHandler):
            def open(self) -> None:
                server_self._clients.add(self)
                for blob in server_self.window.scene_blobs():
                    self._safe_write(blob)

            def _safe_write(self, blob: bytes) -> None:
                try:
                    self.write_message(blob, binary=True)
                except tornado.websocket.WebSocketClosedError:
                    server_self._clients.discard(self)

            def on_message(self, message: Any) -> None:
                pass

            def on_close(self) -> None:
                server_self._clients.discard(self)

            def check_origin(self, origin: str) -> bool:
                return True

        class Page(tornado.web.RequestHandler):
            def get(self) -> None:
                self.set_header("Content-Type", "text/html")
                self.write((VIEWER_ROOT / "index.html").read_text())

        app = tornado.web.Application([
            (r"/", Socket),
            (r"/static/?", Page),
            (r"/static/(.*)", tornado.web.StaticFileHandler, {"path": str(VIEWER_ROOT)}),
        ])
        sockets = tornado.netutil.bind_sockets(self.port, address=self.host)
        self.port = sockets[0].getsockname()[1]
        self._server = tornado.httpserver.HTTPServer(app)
        self._server.add_sockets(sockets)
        self.url = f"http://{self.host}:{self.port}/static/"
        self._loop = tornado.ioloop.IOLoop.current()
        self._ready.set()
        self._loop.start()

    def broadcast(self, blob: bytes) -> None:
        """Send one command to every connected browser (thread-safe)."""
        if self._loop is None:
            return

        def send() -> None:
            for client in list(self._clients):
                client._safe_write(blob)

        self._loop.add_callback(send)

    def stop(self) -> None:
        """Close every connection and stop the thread."""
        if self._loop is None:
            return
        loop = self._loop

        def shutdown() -> None:
            for client in list(self._clients):
                client.close()
            if self._server is not None:
                self._server.stop()
            loop.stop()

        loop.add_callback(shutdown)
        if self._thread is not None:
            self._thread.join(5.0)
        self._loop = None
