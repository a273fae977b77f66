"""run_node, the nodes' console entry point: exit status, error line, finite sources, shutdown work."""
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 (rclpy) not on the path: source env.sh")
from rclpy.node import Node  # noqa: E402
from std_msgs.msg import Int32  # noqa: E402

from bogie_common.node_main import run_node  # noqa: E402
from bogie_common.parameters import ParameterSpec  # noqa: E402
from bogie_common.qos import BLOCK_QOS, STATE_QOS  # noqa: E402


@pytest.fixture
def own_domain(monkeypatch, ros_domain_id):
    """run_node initialises the default context: give it a domain of its own."""
    monkeypatch.setenv("ROS_DOMAIN_ID", str(ros_domain_id))


def test_a_bad_parameter_is_one_error_line_and_status_2(own_domain, capsys):
    class Refuses(Node):
        def __init__(self):
            raise ValueError("speed_m_s: must be > 0,\n   got -1")

    assert run_node(Refuses, "refusing_node", args=[]) == 2
    assert capsys.readouterr().err == "refusing_node: error: speed_m_s: must be > 0, got -1\n"
    assert not rclpy.ok()


def test_a_finite_source_runs_until_finished_then_cleans_up(own_domain):
    events = []

    class Counts(Node):
        def __init__(self):
            super().__init__("counting_node")
            self.finished = False
            self.pub = self.create_publisher(Int32, "/count", BLOCK_QOS)
            self.sent = 0
            self.create_timer(0.01, self._tick)

        def _tick(self):
            self.pub.publish(Int32(data=self.sent))
            self.sent += 1
            self.finished = self.sent == 5

        def destroy_node(self):
            events.append(("destroyed", self.sent))
            return super().destroy_node()

    assert run_node(Counts, "counting_node", args=[]) == 0
    assert events == [("destroyed", 5)]
    assert not rclpy.ok()


def test_profiles_follow_the_conventions():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

    assert (BLOCK_QOS.reliability, BLOCK_QOS.history, BLOCK_QOS.depth, BLOCK_QOS.durability) == (
        ReliabilityPolicy.RELIABLE, HistoryPolicy.KEEP_LAST, 100, DurabilityPolicy.VOLATILE)
    assert (STATE_QOS.reliability, STATE_QOS.depth, STATE_QOS.durability) == (
        ReliabilityPolicy.RELIABLE, 1, DurabilityPolicy.TRANSIENT_LOCAL)


def test_a_signal_between_the_ok_check_and_the_wait_is_a_clean_shutdown(own_domain, monkeypatch):
    """SIGTERM shuts the context down at any moment; when that happens after ``rclpy.ok()``
    was checked, building the wait set raises rclpy's RCLError ("the given context is not
    valid"). That is a shutdown: exit status 0 and the node's shutdown work still runs."""
    import bogie_common.node_main as node_main

    destroyed = []

    class Quiet(Node):
        def __init__(self):
            super().__init__("quiet_node")

        def destroy_node(self):
            destroyed.append(True)
            super().destroy_node()

    class ShutDownMidSpin(node_main.SingleThreadedExecutor):
        def spin_once(self, timeout_sec=None):
            rclpy.shutdown()               # what rclpy's signal handler does, at the worst moment
            super().spin_once(timeout_sec=timeout_sec)

    monkeypatch.setattr(node_main, "SingleThreadedExecutor", ShutDownMidSpin)
    assert run_node(Quiet, "quiet_node", args=[]) == 0
    assert destroyed == [True]



def test_discovery_stays_on_this_host_unless_the_environment_says_otherwise(monkeypatch):
    from bogie_common.node_main import localhost_discovery_by_default

    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    assert localhost_discovery_by_default() == "LOCALHOST"
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    assert localhost_discovery_by_default() == "SUBNET"


def test_a_bad_parameter_file_is_one_line_before_rclpy_reads_it(own_domain, tmp_path, capsys):
    class Declares(Node):
        PARAMETERS = (ParameterSpec("rate_hz", 1.0, "a rate", 0.1, 10.0),)

        def __init__(self):
            super().__init__("declaring_node")

    bad = tmp_path / "bad.yaml"
    bad.write_text("declaring_node:\n  ros__parameters:\n    rate_hz: [1\n")
    assert run_node(Declares, "declaring_node", args=["--ros-args", "--params-file", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"declaring_node: error: {bad}: invalid YAML") and err.count("\n") == 1
    assert run_node(Declares, "declaring_node", args=["--ros-args", "-p", "rate_hz:=50.0"]) == 2
    assert capsys.readouterr().err == ("declaring_node: error: command line: declaring_node: rate_hz: 50.0 is out "
                                       "of range [0.1, 10]\n")


# A node whose one callback runs 1.5 s of Python; SIGINT comes 0.5 s into it. The script
# prints how many callbacks started and how many returned, as destroy_node saw them (where
# the fatigue node writes its checkpoint), then how the process ended.
_INTERRUPTED_CALLBACK = r"""
import json, os, signal, sys, threading, time
import rclpy
from rclpy.node import Node
from bogie_common.node_main import run_node

seen = {}

class Busy(Node):
    def __init__(self):
        super().__init__("busy_node")
        self.started = self.returned = 0
        self.create_timer(0.05, self.work)

    def work(self):
        # busy until 0.5 s after the SIGINT was sent (not for a fixed time: a loaded machine
        # can starve the sending thread past a fixed busy period)
        self.started += 1
        sent = threading.Event()
        if self.started == 1:
            threading.Timer(0.2, lambda: (os.kill(os.getpid(), signal.SIGINT), sent.set())).start()
        sent.wait(30.0)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 0.5:
            pass
        self.returned += 1

    def destroy_node(self):
        seen.update(started=self.started, returned=self.returned)
        super().destroy_node()

if sys.argv[1] == "run_node":
    status = run_node(Busy, "busy_node", args=[])
else:   # the control: the same node spun without run_node's SIGINT handling
    rclpy.init()
    node = Busy()
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.05)
        status = "shut down"
    except KeyboardInterrupt:
        status = "KeyboardInterrupt"
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
print(json.dumps(dict(seen, status=status)))
"""


def test_a_sigint_ends_the_node_between_callbacks_not_inside_one(own_domain):
    from bogie_common.testing import run_fresh_interpreter

    control = run_fresh_interpreter(_INTERRUPTED_CALLBACK, "control", timeout_s=120)
    assert control == {"started": 1, "returned": 0, "status": "KeyboardInterrupt"}   # rclpy alone: cut in half
    ended = run_fresh_interpreter(_INTERRUPTED_CALLBACK, "run_node", timeout_s=120)
    assert ended == {"started": 1, "returned": 1, "status": 0}


def test_an_empty_list_in_a_parameter_file_is_an_empty_array(ros_domain_id, tmp_path):
    """rcl reads ``topics: []`` without a type (NOT_SET, None): the node gets [] for its array
    parameters, whether their default is empty or not."""
    from rclpy.context import Context

    from bogie_common.node_parameters import declare_parameters

    specs = (ParameterSpec("topics", [], "names", type="string_array"),
             ParameterSpec("gains", [1.0, 2.0], "numbers"), ParameterSpec("kept", ["/a"], "names"))
    params = tmp_path / "empty.yaml"
    params.write_text("declaring_node:\n  ros__parameters:\n    topics: []\n    gains: []\n")
    context = Context()
    rclpy.init(context=context, domain_id=ros_domain_id, args=["--ros-args", "--params-file", str(params)])
    try:
        node = Node("declaring_node", context=context)
        assert node._parameter_overrides["topics"].value is None   # what rcl makes of "[]"
        assert declare_parameters(node, specs) == {"topics": [], "gains": [], "kept": ["/a"]}
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
