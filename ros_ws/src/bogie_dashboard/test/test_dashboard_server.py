"""The dashboard's HTTP/SSE server without ROS: access policy, read-only assets, event stream.

Reference for the stream format: WHATWG HTML Living Standard, "Server-sent events"
(an event is ``field: value`` lines ended by a blank line; ``data`` carries the payload,
``id`` the last event id, ``retry`` the reconnection time in ms). Expected files are read
from disk by the test, expected snapshots are made by the test.
"""
from __future__ import annotations

import http.client
import json
import re
import socket
from pathlib import Path

import pytest

from bogie_dashboard.access import DashboardConfigError, check_settings, is_loopback
from bogie_dashboard.server import DashboardServer

ASSETS = Path(__file__).resolve().parents[1] / "bogie_dashboard" / "assets"
TOKEN = "s3cret-token_for.tests~0123"
SNAPSHOT = {"fatigue": {"critical_index": 1, "hotspots": [{"key": "17/z1", "damage": 0.25}]},
            "life_km": "Infinity", "text": "line one\nline two \u00e9"}


def request(port: int, path: str, method: str = "GET", headers: dict | None = None,
            read_body: bool = True):
    """One raw request (http.client sends the path exactly as given: no normalisation)."""
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    connection.putrequest(method, path, skip_accept_encoding=True, skip_host="Host" in (headers or {}))
    for name, value in (headers or {}).items():
        connection.putheader(name, value)
    connection.endheaders()
    response = connection.getresponse()
    body = response.read() if read_body else b""
    connection.close()
    return response, body


@pytest.fixture
def protected():
    with DashboardServer(lambda: SNAPSHOT, port=0, token=TOKEN, update_rate_hz=20.0) as server:
        yield server


@pytest.fixture
def open_server():
    with DashboardServer(lambda: SNAPSHOT, port=0, update_rate_hz=20.0, max_streams=2) as server:
        yield server


RESOURCES = ["/", "/assets/index.html", "/assets/dashboard.js", "/assets/dashboard.css",
             "/events", "/state.json", "/no/such/thing", "/assets/../server.py"]


@pytest.mark.parametrize("path", RESOURCES)
def test_request_without_token_is_refused_with_401(protected, path):
    response, body = request(protected.port, path)
    assert response.status == 401
    assert response.getheader("WWW-Authenticate", "").startswith("Bearer")
    assert b"<html" not in body.lower() and b"data:" not in body


@pytest.mark.parametrize("headers", [{"Authorization": "Bearer wrong-token-0123456789"},
                                     {"X-Access-Token": TOKEN[:-1]},
                                     {"Cookie": "bogie_dashboard_token=" + TOKEN + "x"}])
@pytest.mark.parametrize("path", ["/", "/events", "/assets/dashboard.js"])
def test_request_with_a_wrong_token_is_refused_with_403(protected, path, headers):
    response, body = request(protected.port, path, headers=headers)
    assert response.status == 403


def test_wrong_token_in_query_is_refused(protected):
    assert request(protected.port, "/?token=" + TOKEN.upper())[0].status == 403


def test_token_in_query_becomes_a_cookie_and_leaves_the_address_bar(protected):
    response, _ = request(protected.port, "/?token=" + TOKEN)
    assert response.status == 303
    assert response.getheader("Location") == "/"
    cookie = response.getheader("Set-Cookie")
    assert cookie.startswith(f"bogie_dashboard_token={TOKEN};")
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie
    page = (ASSETS / "index.html").read_bytes()
    for headers in ({"Cookie": cookie.split(";")[0]}, {"Authorization": "Bearer " + TOKEN},
                    {"X-Access-Token": TOKEN}):
        response, body = request(protected.port, "/", headers=headers)
        assert response.status == 200 and body == page


def test_event_stream_accepts_the_token_in_the_query(protected):
    response, _ = request(protected.port, "/events?token=" + TOKEN, read_body=False)
    assert response.status == 200
    assert response.getheader("Content-Type").startswith("text/event-stream")
    response.close()


@pytest.mark.parametrize("path", [
    "/assets/../server.py", "/assets/..%2fserver.py", "/assets/%2e%2e/server.py",
    "/assets/%2e%2e%2f%2e%2e%2fdashboard_node.py", "/../dashboard_node.py", "/assets/../../dashboard_node.py",
    "/assets//etc/passwd", "/assets/%2fetc%2fpasswd", "//etc/passwd", "/etc/passwd", "/assets/",
    "/assets", "/assets/server.py", "/assets/state.py", "/assets/index.html/..", "/assets/./index.html",
    "/assets/INDEX.HTML", "/assets/index.html%00.py", "/%2e%2e/%2e%2e/setup.py", "/server.py",
    "/dashboard.js", "/index.html"])
def test_path_outside_the_assets_gets_404(protected, path):
    response, body = request(protected.port, path, headers={"X-Access-Token": TOKEN})
    assert response.status == 404
    assert b"import" not in body and b"root:" not in body


def test_every_asset_the_page_references_is_served_as_on_disk(open_server):
    page = (ASSETS / "index.html").read_text(encoding="utf-8")
    referenced = set(re.findall(r'(?:src|href)="(/assets/[^"]+)"', page))
    assert {"/assets/dashboard.js", "/assets/dashboard.css"} <= referenced
    for path in referenced:
        response, body = request(open_server.port, path)
        assert response.status == 200, path
        assert body == (ASSETS / path.removeprefix("/assets/")).read_bytes()
        assert response.getheader("X-Content-Type-Options") == "nosniff"
    # Nothing is fetched from elsewhere: no absolute URL in the page, script or style.
    for name in ("index.html", "dashboard.js", "dashboard.css"):
        text = (ASSETS / name).read_text(encoding="utf-8")
        assert not re.search(r"(?:src|href|url)\s*[=(]\s*[\"']?(?:https?:)?//", text), name
        assert "fetch(" not in text and "XMLHttpRequest" not in text


def test_content_security_policy_allows_only_the_server_itself(open_server):
    response, _ = request(open_server.port, "/")
    policy = dict(part.strip().split(" ", 1) for part in response.getheader("Content-Security-Policy").split(";"))
    assert policy["default-src"] == "'none'"
    assert policy["script-src"] == policy["connect-src"] == "'self'"


@pytest.mark.parametrize("method", ["POST", "PUT", "DELETE", "PATCH", "OPTIONS"])
def test_no_method_changes_state(protected, method):
    path = "/state.json"
    assert request(protected.port, path, method)[0].status == 401
    response, _ = request(protected.port, path, method, headers={"X-Access-Token": TOKEN})
    assert response.status == 405
    assert response.getheader("Allow") == "GET, HEAD"


def read_events(response, count: int) -> list[dict]:
    """Parse ``count`` events of an SSE stream into dicts of their fields."""
    events, fields = [], {}
    while len(events) < count:
        line = response.fp.readline().decode("utf-8")
        assert line.endswith("\n"), "stream ended early"
        line = line.rstrip("\n")
        if not line:
            if fields:
                events.append(fields)
            fields = {}
        elif not line.startswith(":"):
            name, _, value = line.partition(":")
            fields[name] = value.removeprefix(" ")
    return events


def test_event_stream_sends_the_snapshot_as_json_events(open_server):
    response, _ = request(open_server.port, "/events", read_body=False)
    assert response.status == 200
    assert response.getheader("Content-Type") == "text/event-stream; charset=utf-8"
    assert response.getheader("Cache-Control") == "no-store"
    events = read_events(response, 4)
    response.close()
    assert events[0] == {"retry": "2000"}
    ids = [int(e["id"]) for e in events[1:]]
    assert ids == sorted(ids) and len(set(ids)) == 3
    for event in events[1:]:
        assert json.loads(event["data"]) == SNAPSHOT


def test_state_json_is_the_snapshot(open_server):
    response, body = request(open_server.port, "/state.json")
    assert response.status == 200 and response.getheader("Content-Type") == "application/json"
    assert json.loads(body) == SNAPSHOT


def test_head_sends_no_body(open_server):
    response, body = request(open_server.port, "/", "HEAD")
    assert response.status == 200 and body == b""
    assert int(response.getheader("Content-Length")) == (ASSETS / "index.html").stat().st_size


def test_without_a_token_a_foreign_host_header_is_refused(open_server):
    """DNS rebinding: a page from elsewhere that resolves its own name to 127.0.0.1."""
    assert request(open_server.port, "/", headers={"Host": "attacker.example:80"})[0].status == 403
    for host in (f"127.0.0.1:{open_server.port}", f"localhost:{open_server.port}", "localhost"):
        assert request(open_server.port, "/", headers={"Host": host})[0].status == 200


def test_open_streams_are_bounded(open_server):
    streams = [request(open_server.port, "/events", read_body=False)[0] for _ in range(2)]
    assert [s.status for s in streams] == [200, 200]
    read_events(streams[1], 2)  # both are being served
    assert request(open_server.port, "/events")[0].status == 503
    for s in streams:
        s.close()


def test_stop_closes_open_streams():
    server = DashboardServer(lambda: SNAPSHOT, port=0, update_rate_hz=20.0)
    server.start()
    response, _ = request(server.port, "/events", read_body=False)
    read_events(response, 2)
    server.stop()
    remaining = response.fp.read()  # returns at end of stream instead of hanging
    assert b"data:" not in remaining.split(b"\n\n")[-1]
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", server.port), timeout=2).close()


def test_port_zero_picks_a_free_port_and_the_url_names_it():
    with DashboardServer(lambda: SNAPSHOT, port=0, token=TOKEN) as server:
        assert server.port > 0
        assert server.url == f"http://127.0.0.1:{server.port}/"
        assert server.login_url == f"http://127.0.0.1:{server.port}/?token={TOKEN}"


@pytest.mark.parametrize("address", ["0.0.0.0", "::", "192.0.2.10", "10.1.2.3", "train-gateway.local"])
def test_a_non_loopback_address_without_token_refuses_to_start(address):
    with pytest.raises(DashboardConfigError, match="requires an access token"):
        DashboardServer(lambda: SNAPSHOT, address=address, port=0)


@pytest.mark.parametrize("address", ["0.0.0.0", "192.0.2.10"])
def test_a_non_loopback_address_with_token_passes_the_policy(address):
    check_settings(address, 0, TOKEN)  # no exception (not bound: tests stay on loopback)


@pytest.mark.parametrize("token, problem", [("short", "at least 16"), ("has space in the token", "A-Z"),
                                            ("semi;colon;breaks;cookies", "A-Z"),
                                            ("plus+becomes+space+in+queries", "A-Z")])
def test_unusable_tokens_are_refused(token, problem):
    with pytest.raises(DashboardConfigError, match=problem):
        check_settings("127.0.0.1", 0, token)


@pytest.mark.parametrize("rate", [0, -1.0, 1000.0, float("nan")])
def test_bad_update_rate_is_refused(rate):
    with pytest.raises(DashboardConfigError, match="update_rate_hz"):
        DashboardServer(lambda: SNAPSHOT, port=0, update_rate_hz=rate)


def test_a_port_in_use_is_a_clear_error(open_server):
    with pytest.raises(DashboardConfigError, match="cannot listen"):
        DashboardServer(lambda: SNAPSHOT, port=open_server.port)


@pytest.mark.parametrize("address, loopback", [
    ("127.0.0.1", True), ("127.8.9.10", True), ("::1", True), ("[::1]", True), ("localhost", True),
    ("0.0.0.0", False), ("::", False), ("10.0.0.1", False), ("192.168.1.5", False),
    ("localhost.evil.example", False), ("", False)])
def test_is_loopback(address, loopback):
    assert is_loopback(address) is loopback


def test_state_json_is_the_ticks_text_not_a_snapshot_per_request():
    """A script asking 40 times in a burst gets the text built at the last tick: a request costs
    a socket write, not a snapshot (at most one build per tick, plus the first request's)."""
    import time

    built = []

    def snapshot():
        built.append(time.monotonic())
        return {"n": len(built)}

    with DashboardServer(snapshot, port=0, update_rate_hz=2.0) as server:   # a tick every 0.5 s
        time.sleep(0.3)
        assert built == []   # nobody reads: nothing is built
        t0 = time.monotonic()
        answers = [json.loads(request(server.port, "/state.json")[1])["n"] for _ in range(40)]
        elapsed = time.monotonic() - t0
    assert len(set(answers)) <= len(built) <= 2 + elapsed / 0.5
    assert answers == sorted(answers) and answers[0] >= 1


def test_a_pre_encoded_snapshot_is_sent_as_it_is():
    text = json.dumps(SNAPSHOT, separators=(",", ":"))
    with DashboardServer(lambda: text, port=0, update_rate_hz=20.0) as server:
        assert request(server.port, "/state.json")[1] == text.encode()
        response, _ = request(server.port, "/events", read_body=False)
        events = read_events(response, 2)
        response.close()
    assert events[1]["data"] == text


def test_a_document_is_built_per_request_and_protected_like_the_rest():
    built = []

    def document():
        built.append(1)
        return '{"all":[1,2,3]}'
    with DashboardServer(lambda: SNAPSHOT, port=0, token=TOKEN, update_rate_hz=20.0,
                         documents={"/hotspots.json": document}) as server:
        refused, _ = request(server.port, "/hotspots.json")
        assert refused.status == 401 and not built
        for expected in (1, 2):
            response, body = request(server.port, "/hotspots.json", headers={"Authorization": "Bearer " + TOKEN})
            assert response.status == 200 and response.getheader("Content-Type") == "application/json"
            assert json.loads(body) == {"all": [1, 2, 3]} and len(built) == expected
