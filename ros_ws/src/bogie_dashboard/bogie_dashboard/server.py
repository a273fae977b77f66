"""The dashboard's HTTP server: one page, its assets and a server-sent-events stream.

Standard library only (``http.server``), so the train's computer needs nothing but Python
and a browser. Read-only by construction: the only methods served are GET and HEAD, and
the only resources are

* ``/``                the page (``assets/index.html``),
* ``/assets/<name>``   a file of the ``assets`` folder, read into memory at start-up (a
                       request can only name one of those; anything else, ``..`` included,
                       is 404 without touching the file system),
* ``/events``          server-sent events (WHATWG HTML, "Server-sent events"): one
                       ``data:`` line of JSON with the state snapshot, ``update_rate_hz``
                       times a second,
* ``/state.json``      the current snapshot once (for scripts and tests): the text of the
                       broadcaster's latest frame, at most one tick old,
* ``documents``        further JSON documents built when asked (the dashboard node's
                       ``/hotspots.json``: every hotspot's row, where the snapshot lists the
                       table's top ones).

A broadcaster thread builds and serialises one snapshot per tick and every open stream and
every ``/state.json`` request sends that same text, so the cost grows neither with the number
of viewers (bounded by ``max_streams``) nor with how often scripts ask: a request costs a
socket write, never a snapshot under the GIL the graph may share (bench/bench_graph.py
asks 20 times a second). It ticks only while someone reads (an open stream, or a request
in the last ``IDLE_S`` seconds); the first request after a pause builds a snapshot itself.
Access control is in :mod:`.access`.
"""
from __future__ import annotations

import math
import socket
import threading
import time
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Callable
from urllib.parse import unquote, urlsplit

from .access import COOKIE_NAME, DashboardConfigError, authorize, check_settings, public_url
from .state import encode_json

ASSETS_DIR = Path(__file__).with_name("assets")
_CONTENT_TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".svg": "image/svg+xml",
}
_SECURITY_HEADERS = {
    "Cache-Control": "no-store",
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
    "Referrer-Policy": "no-referrer",
    # Nothing from outside, no inline script: the page works offline and cannot be made
    # to load or send anything elsewhere.
    "Content-Security-Policy": "default-src 'none'; script-src 'self'; style-src 'self'; "
                               "img-src 'self'; connect-src 'self'; base-uri 'none'; "
                               "form-action 'none'; frame-ancestors 'none'",
}
MAX_UPDATE_RATE_HZ = 30.0
IDLE_S = 10.0    # the broadcaster stops ticking this long after the last reader


def load_assets(folder: Path = ASSETS_DIR) -> dict[str, tuple[bytes, str]]:
    """The files the server may send, by URL path: ``/`` for index.html, ``/assets/<name>``."""
    assets = {}
    for path in sorted(folder.iterdir()):
        if path.is_file() and path.suffix in _CONTENT_TYPES:
            assets["/assets/" + path.name] = (path.read_bytes(), _CONTENT_TYPES[path.suffix])
    if "/assets/index.html" not in assets:
        raise DashboardConfigError(f"assets: {folder} has no index.html")
    assets["/"] = assets["/assets/index.html"]
    return assets


class _Broadcaster:
    """Ticks at a fixed rate while read; each tick serialises one snapshot into the frame all
    streams send and the body every ``/state.json`` answer sends."""

    def __init__(self, snapshot: Callable[[], dict | str], period_s: float):
        self._snapshot = snapshot
        self._period_s = period_s
        self._cond = threading.Condition()
        self._build_lock = threading.Lock()
        self._frame_number = 0
        self._frame = b""
        self._body = b""
        self._built_at = -math.inf
        self._wanted_until = -math.inf
        self._stopping = False
        self._thread = threading.Thread(target=self._run, name="dashboard-broadcaster", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        if self._thread.is_alive():
            self._thread.join()

    def _want(self) -> None:
        """Someone reads: tick (again) for the next IDLE_S seconds."""
        with self._cond:
            self._wanted_until = time.monotonic() + IDLE_S
            self._cond.notify_all()

    def _wanted(self) -> bool:
        return self._stopping or time.monotonic() < self._wanted_until

    def refresh(self, max_age_s: float | None = None) -> int:
        """Build a frame unless the latest is at most ``max_age_s`` (default: a tick) old; its
        number. Concurrent callers wait for one build and share it."""
        max_age_s = self._period_s if max_age_s is None else max_age_s
        with self._build_lock:
            with self._cond:
                if self._frame_number and time.monotonic() - self._built_at <= max_age_s:
                    return self._frame_number
            snapshot = self._snapshot()
            payload = snapshot if isinstance(snapshot, str) else encode_json(snapshot)
            with self._cond:
                self._frame_number += 1
                self._frame = f"id: {self._frame_number}\ndata: {payload}\n\n".encode()
                self._body = payload.encode()
                self._built_at = time.monotonic()
                self._cond.notify_all()
                return self._frame_number

    def body(self) -> bytes:
        """The latest snapshot's JSON, at most one tick old (built now after a pause)."""
        self._want()
        self.refresh(2 * self._period_s)
        with self._cond:
            return self._body

    def _run(self) -> None:
        next_tick = time.monotonic()
        while True:
            with self._cond:
                self._cond.wait_for(self._wanted)
                if self._stopping:
                    return
            # A frame a request built less than half a tick ago stands for this tick's.
            self.refresh(self._period_s / 2)
            with self._cond:
                next_tick += self._period_s
                # After a stall or a pause, tick on from now, not in a burst.
                next_tick = max(next_tick, time.monotonic())
                self._cond.wait_for(lambda: self._stopping, timeout=max(0.0, next_tick - time.monotonic()))

    def next_frame(self, after: int, timeout_s: float) -> tuple[int, bytes] | None:
        """The first frame newer than ``after``; ``(after, b"")`` on time-out; None when stopping."""
        self._want()
        with self._cond:
            self._cond.wait_for(lambda: self._stopping or self._frame_number > after, timeout=timeout_s)
            if self._stopping:
                return None
            if self._frame_number <= after:
                return after, b""
            return self._frame_number, self._frame


class DashboardServer:
    """Serves the dashboard page and a live stream of ``snapshot()`` (a dict, or its JSON text)
    on ``address:port``.

    ``port`` 0 picks a free port (see :attr:`port`, :attr:`url`). ``token`` empty means no
    access control, which :func:`.access.check_settings` allows on loopback only; a bad
    setting raises :class:`~.access.DashboardConfigError` before anything is bound.
    """

    def __init__(self, snapshot: Callable[[], dict | str], address: str = "127.0.0.1", port: int = 0,
                 token: str = "", update_rate_hz: float = 4.0, max_streams: int = 16,
                 log: Callable[[str], None] | None = None, assets_dir: Path = ASSETS_DIR,
                 documents: dict[str, Callable[[], str]] | None = None):
        check_settings(address, port, token)
        if not (isinstance(update_rate_hz, (int, float)) and 0 < update_rate_hz <= MAX_UPDATE_RATE_HZ):
            raise DashboardConfigError(
                f"update_rate_hz: must be > 0 and <= {MAX_UPDATE_RATE_HZ}, got {update_rate_hz!r}")
        self._assets = load_assets(assets_dir)
        self._documents = dict(documents or {})   # path -> JSON text, built per request
        self._token = token
        self._address = address
        self._log = log
        self._max_streams = max_streams
        self._streams = 0
        self._streams_lock = threading.Lock()
        self.update_rate_hz = float(update_rate_hz)
        self._broadcaster = _Broadcaster(snapshot, 1.0 / update_rate_hz)
        server_class = type("_Server", (ThreadingHTTPServer,), {
            "address_family": socket.AF_INET6 if ":" in address else socket.AF_INET,
            "daemon_threads": True,
        })
        try:
            self._httpd = server_class((address.strip("[]"), port), _Handler)
        except OSError as error:
            raise DashboardConfigError(f"address/port: cannot listen on {address}:{port}: {error}") from error
        self._httpd.dashboard = self
        # serve_forever checks for shutdown every poll interval: stop() waits up to that long.
        self._serve_thread = threading.Thread(target=self._httpd.serve_forever, args=(0.1,),
                                              name="dashboard-http", daemon=True)
        self._started = False

    @property
    def port(self) -> int:
        """The port listened on (the one picked when 0 was asked for)."""
        return self._httpd.server_address[1]

    @property
    def url(self) -> str:
        """The page's URL, without the token."""
        return public_url(self._address, self.port)

    @property
    def login_url(self) -> str:
        """The URL that opens the page in a browser: with ``?token=`` when a token is set."""
        return self.url + (f"?token={self._token}" if self._token else "")

    @property
    def open_streams(self) -> int:
        with self._streams_lock:
            return self._streams

    def start(self) -> None:
        if not self._started:
            self._started = True
            self._broadcaster.start()
            self._serve_thread.start()

    def stop(self) -> None:
        """Close every stream and the listening socket (idempotent)."""
        self._broadcaster.stop()
        if self._started:
            self._httpd.shutdown()
            self._serve_thread.join()
        self._httpd.server_close()

    def __enter__(self) -> "DashboardServer":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


class _Handler(BaseHTTPRequestHandler):
    server_version = "bogie-dashboard"
    sys_version = ""
    timeout = 10.0  # a client that sends no request line in time is dropped

    @property
    def dashboard(self) -> DashboardServer:
        return self.server.dashboard

    def log_message(self, format: str, *args) -> None:  # noqa: A002 (base class signature)
        if self.dashboard._log is not None:
            self.dashboard._log(f"{self.address_string()} {format % args}")

    def _reply(self, status: int, body: bytes = b"", content_type: str = "text/plain; charset=utf-8",
               headers: dict | None = None, send_body: bool = True) -> None:
        self.send_response(status)
        for name, value in {**_SECURITY_HEADERS, **(headers or {})}.items():
            self.send_header(name, value)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        if send_body:
            self.wfile.write(body)

    def _refuse(self, status: int, headers: dict | None = None, send_body: bool = True) -> None:
        status = HTTPStatus(status)
        self._reply(status, f"{status.value} {status.phrase}\n".encode(), headers=headers, send_body=send_body)

    def _authorized(self, query: str, send_body: bool) -> tuple[bool, bool]:
        status, from_query = authorize(self.dashboard._token, query, self.headers)
        if status == 200:
            return True, from_query
        headers = {"WWW-Authenticate": 'Bearer realm="bogie dashboard"'} if status == 401 else None
        self._refuse(status, headers, send_body)
        return False, False

    def do_GET(self) -> None:
        self._get(send_body=True)

    def do_HEAD(self) -> None:
        self._get(send_body=False)

    def _read_only(self) -> None:
        if self._authorized(urlsplit(self.path).query, True)[0]:
            self._refuse(HTTPStatus.METHOD_NOT_ALLOWED, {"Allow": "GET, HEAD"})

    do_POST = do_PUT = do_DELETE = do_PATCH = do_OPTIONS = _read_only

    def _get(self, send_body: bool) -> None:
        parts = urlsplit(self.path)
        allowed, token_in_query = self._authorized(parts.query, send_body)
        if not allowed:
            return
        path = unquote(parts.path)
        cookie = {"Set-Cookie": f"{COOKIE_NAME}={self.dashboard._token}; Path=/; HttpOnly; SameSite=Strict"} \
            if token_in_query else {}
        if token_in_query and path == "/":
            # Move the token from the address bar into a cookie the page's requests carry.
            self._reply(HTTPStatus.SEE_OTHER, headers={**cookie, "Location": "/"}, send_body=send_body)
        elif path in self.dashboard._assets:
            body, content_type = self.dashboard._assets[path]
            self._reply(HTTPStatus.OK, body, content_type, cookie, send_body)
        elif path == "/state.json":
            body = self.dashboard._broadcaster.body()
            self._reply(HTTPStatus.OK, body, "application/json", cookie, send_body)
        elif path == "/events":
            self._stream(cookie, send_body)
        elif path in self.dashboard._documents:
            body = self.dashboard._documents[path]().encode("utf-8") if send_body else b""
            self._reply(HTTPStatus.OK, body, "application/json", cookie, send_body)
        else:
            self._refuse(HTTPStatus.NOT_FOUND, send_body=send_body)

    def _stream(self, cookie: dict, send_body: bool) -> None:
        dashboard = self.dashboard
        with dashboard._streams_lock:
            full = dashboard._streams >= dashboard._max_streams
            if not full:
                dashboard._streams += 1
        if full:
            self._refuse(HTTPStatus.SERVICE_UNAVAILABLE, {"Retry-After": "10"}, send_body)
            return
        try:
            self.send_response(HTTPStatus.OK)
            for name, value in {**_SECURITY_HEADERS, **cookie}.items():
                self.send_header(name, value)
            self.send_header("Content-Type", "text/event-stream; charset=utf-8")
            self.end_headers()
            if not send_body:
                return
            self.connection.settimeout(10.0)  # a viewer that stops reading is dropped
            self.wfile.write(b"retry: 2000\n\n")
            last = dashboard._broadcaster.refresh() - 1   # the first frame sent is at most a tick old
            while True:
                frame = dashboard._broadcaster.next_frame(last, timeout_s=5.0)
                if frame is None:
                    return
                last, data = frame
                self.wfile.write(data or b": keep-alive\n\n")
                self.wfile.flush()
        except (BrokenPipeError, ConnectionResetError, TimeoutError, socket.timeout):
            return
        finally:
            self.close_connection = True
            with dashboard._streams_lock:
                dashboard._streams -= 1
