"""The dashboard in a real browser: Debian's headless chromium, driven over W3C WebDriver.

The real graph (fixture ``graph_nodes``: dynamics -> stress -> fatigue and the recorder,
live on a random track) publishes FatigueState / StressEnvelope / ForceBlock / diagnostics, the
dashboard node serves the page, and an independent observer node records what was on
``/bogie/fatigue_state``. The test asserts that the damage the page shows for the critical
hotspot is the value of the fatigue-state message it claims to show (matched by its time
stamp) and that it grows as the run proceeds; it measures the page's update rate, checks
the DOM does not grow, and saves screenshots to build/artifacts/.

chromedriver is spoken to with the standard library (the W3C WebDriver protocol is JSON
over HTTP), so no Python package and no browser download is needed: scripts/install_browser.sh
installs chromium and chromium-driver. Without them the test is skipped, except in CI
(CI=true), where a missing browser is a failure: CI must run it.
"""
from __future__ import annotations

import base64
import collections
import json
import math
import os
import re
import shutil
import subprocess
import threading
import time
import urllib.request
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")
from bogie_common.hotspot_names import hotspot_names  # noqa: E402
from bogie_msgs.msg import FatigueState  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from bogie_dashboard.dashboard_node import DashboardNode  # noqa: E402
from bogie_common.testing import wait_for  # noqa: E402

REPO = Path(__file__).resolve().parents[4]
ARTIFACTS = REPO / "build" / "artifacts"
TOKEN = "browser-test-token-0123456789"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--disable-dev-shm-usage", "--window-size=1280,800",
                  # for the record of the page's JavaScript heap (window.gc, precise sizes)
                  "--js-flags=--expose-gc", "--enable-precise-memory-info"]

# ---- the graph: the real dynamics -> stress -> fatigue nodes and the recorder --------------

# Live (wall-clock) blocks of 0.02 s so the page sees new data many times a second.
BLOCK_SAMPLES = 200


@pytest.fixture
def graph_nodes(ros_context, small_table, damaging_sn, tmp_path):
    """The graph's nodes, spun with the dashboard in one executor: the Table 8.2 vehicle on a
    random FRA class 4 track, live; the small frame table; a fatigue model under which the
    frame's few-MPa stresses do damage, so the page's value must change as the run goes on."""
    from bogie_recording.recorder_node import RecorderNode
    from bogie_dynamics.dynamics_node import DynamicsNode
    from bogie_fatigue.fatigue_node import FatigueNode
    from bogie_stress.stress_node import StressNode

    fatigue = [Parameter(f"sn.{key}", value=value) for key, value in damaging_sn.items()]
    nodes = [
        DynamicsNode(context=ros_context, parameter_overrides=[
            Parameter("irregularities", value="[{type: random, spectrum: fra4, seed: 8}]"),
            Parameter("speed_m_s", value=80 / 3.6), Parameter("block_size", value=BLOCK_SAMPLES),
            Parameter("pacing", value="wall_clock")]),
        StressNode(context=ros_context, parameter_overrides=[Parameter("table_path", value=str(small_table))]),
        FatigueNode(context=ros_context, parameter_overrides=[*fatigue, Parameter("publish_rate_hz", value=4.0)]),
        RecorderNode(context=ros_context, parameter_overrides=[
            Parameter("output_dir", value=str(tmp_path / "bags")), Parameter("pattern", value="/bogie/.*")]),
    ]
    yield nodes
    for node in nodes:
        node.destroy_node()


class FatigueObserver(Node):
    """Records the critical hotspot's damage of every FatigueState seen, by time stamp."""

    def __init__(self, context):
        super().__init__("fatigue_observer", context=context)
        self.by_stamp: collections.OrderedDict[float, tuple[str, float]] = collections.OrderedDict()
        self._lock = threading.Lock()
        self.create_subscription(FatigueState, "/bogie/fatigue_state", self._on_fatigue, 50)

    def _on_fatigue(self, msg: FatigueState) -> None:
        if not msg.element_ids:  # the fatigue node's state before its first stress block
            return
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        i = msg.critical_index
        with self._lock:
            self.by_stamp[stamp] = (f"{msg.element_ids[i]}/{hotspot_names(msg)[0][i]}", msg.damage_with_residue[i],
                                    msg.critical_damage)
            while len(self.by_stamp) > 1000:
                self.by_stamp.popitem(last=False)

    def lookup(self, stamp: float):
        with self._lock:
            matches = [v for s, v in self.by_stamp.items() if abs(s - stamp) < 1e-6]
        return matches[0] if matches else None


# ---- a minimal W3C WebDriver client ---------------------------------------------------------

class WebDriver:
    """Just what the test needs of the W3C WebDriver protocol (JSON over HTTP to chromedriver)."""

    def __init__(self, chromedriver: str, chromium: str, profile_dir: Path, log_path: Path):
        self._process = subprocess.Popen([chromedriver, "--port=0", f"--log-path={log_path}"],
                                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        deadline = time.monotonic() + 20
        port = None
        while port is None and time.monotonic() < deadline:
            line = self._process.stdout.readline()
            if not line:
                break
            match = re.search(r"started successfully on port (\d+)", line)
            port = int(match.group(1)) if match else None
        if port is None:
            self._process.kill()
            raise RuntimeError("chromedriver did not report its port")
        threading.Thread(target=self._process.stdout.read, daemon=True).start()  # drain
        self._base = f"http://127.0.0.1:{port}"
        self._session = None
        caps = {"capabilities": {"alwaysMatch": {"browserName": "chrome", "goog:chromeOptions": {
            "binary": chromium, "args": CHROMIUM_FLAGS + [f"--user-data-dir={profile_dir}"]}}}}
        self._session = self._call("POST", "/session", caps)["sessionId"]

    def _call(self, method: str, path: str, body: dict | None = None, timeout_s: float = 60.0):
        url = self._base + (path if self._session is None or path == "/session"
                            else f"/session/{self._session}{path}")
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(url, data=data, method=method,
                                         headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(request, timeout=timeout_s) as response:
                return json.loads(response.read())["value"]
        except urllib.error.HTTPError as error:
            raise RuntimeError(f"WebDriver {method} {path}: {error.read()[:500]!r}") from error

    def get(self, url: str) -> None:
        self._call("POST", "/url", {"url": url})

    def execute(self, script: str, *args):
        return self._call("POST", "/execute/sync", {"script": script, "args": list(args)})

    def set_window_size(self, width: int, height: int) -> None:
        self._call("POST", "/window/rect", {"width": width, "height": height})

    def screenshot(self, path: Path) -> None:
        path.write_bytes(base64.b64decode(self._call("GET", "/screenshot")))

    def quit(self) -> None:
        try:
            if self._session is not None:
                self._call("DELETE", "", timeout_s=20)
        finally:
            self._process.terminate()
            try:
                self._process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()


@pytest.fixture
def browser(tmp_path):
    chromium, chromedriver = shutil.which("chromium"), shutil.which("chromedriver")
    if not (chromium and chromedriver):
        reason = ("Debian's chromium and chromium-driver are not installed "
                  "(scripts/install_browser.sh installs them; .ci/run calls it)")
        if os.environ.get("CI"):
            pytest.fail(f"CI must run the browser test: {reason}")
        pytest.skip(reason)
    driver = WebDriver(chromedriver, chromium, tmp_path / "chromium-profile", tmp_path / "chromedriver.log")
    yield driver
    driver.quit()


# ---- the test ---------------------------------------------------------------------------------

PAGE_STATE = """
if (window.gc) window.gc();
const big = document.getElementById('critical-damage');
return {stamp: big.dataset.stamp || null, value: big.dataset.value || null, key: big.dataset.key || null,
        text: big.textContent, renders: window.bogieDashboard ? window.bogieDashboard.renders : 0,
        now_ms: performance.now(), elements: document.getElementsByTagName('*').length,
        heap_bytes: performance.memory ? performance.memory.usedJSHeapSize : null,
        connection: document.getElementById('connection').textContent,
        critical_rows: document.querySelectorAll('.hotspot.critical').length,
        rows: document.querySelectorAll('.hotspot').length,
        stress_points: document.querySelector('#stress-plot polygon').getAttribute('points') || '',
        recorder_file: document.getElementById('recorder-file').textContent};
"""


def shown_percent(text: str) -> float:
    return float(text.replace("%", "").strip())


@pytest.mark.slow
def test_page_shows_the_topic_damage_live(ros_context, graph_nodes, browser):
    dashboard = DashboardNode(context=ros_context, parameter_overrides=[
        Parameter("port", value=0), Parameter("token", value=TOKEN), Parameter("update_rate_hz", value=4.0)])
    observer = FatigueObserver(ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in [*graph_nodes, dashboard, observer]:
        executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        browser.get(dashboard.login_url)
        first = wait_for(lambda: (lambda s: s if s["stamp"] else None)(browser.execute(PAGE_STATE)),
                         30, "the page to show a fatigue state")
        # The value shown is the one on the topic, for the message the page says it shows.
        on_topic = wait_for(lambda: observer.lookup(float(first["stamp"])), 5, "the observer to see it")
        key, damage, d_crit = on_topic
        assert first["key"] == key
        assert float(first["value"]) == damage
        assert shown_percent(first["text"]) == pytest.approx(100 * damage / d_crit, abs=0.006)
        assert first["rows"] == len(graph_nodes[1].table.element_ids) and first["critical_rows"] == 1
        assert first["connection"] == "live"

        time.sleep(4.0)
        later = browser.execute(PAGE_STATE)
        key2, damage2, _ = observer.lookup(float(later["stamp"]))
        assert float(later["stamp"]) > float(first["stamp"])
        assert float(later["value"]) == damage2 and later["key"] == key2
        assert damage2 > damage, "the damage shown must grow as the run proceeds"
        assert len(later["stress_points"].split()) > 20, "the stress trace is drawn"
        assert later["recorder_file"].endswith(".mcap")
        # Fixed DOM: updates reuse the elements they made.
        assert later["elements"] == first["elements"]

        rate = (later["renders"] - first["renders"]) / ((later["now_ms"] - first["now_ms"]) / 1000.0)
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        # A 1280 x 800 viewport, as on a 10" tablet in landscape.
        frame = browser.execute("return [window.outerWidth - window.innerWidth, "
                                "window.outerHeight - window.innerHeight];")
        browser.set_window_size(1280 + frame[0], 800 + frame[1])
        browser.screenshot(ARTIFACTS / "dashboard_tablet_1280x800.png")
        height = browser.execute("return document.documentElement.scrollHeight;")
        browser.set_window_size(1280 + frame[0], int(height) + frame[1])
        browser.screenshot(ARTIFACTS / "dashboard_full_page.png")
        (ARTIFACTS / "dashboard_update_rate.json").write_text(json.dumps({
            "configured_update_rate_hz": 4.0, "measured_page_updates_per_s": rate,
            "measured_over_s": (later["now_ms"] - first["now_ms"]) / 1000.0,
            "dom_elements": later["elements"],
            "js_heap_bytes_after_gc": [first["heap_bytes"], later["heap_bytes"]]}, indent=2) + "\n")
        print(f"page update rate: {rate:.2f} /s (configured 4 /s); screenshots in {ARTIFACTS}")
        assert rate >= 2.0, f"the page updated {rate:.2f} times a second, fewer than 2"
        assert math.isfinite(rate)
    finally:
        executor.shutdown()
        spinner.join(timeout=10)
        observer.destroy_node()
        dashboard.destroy_node()
