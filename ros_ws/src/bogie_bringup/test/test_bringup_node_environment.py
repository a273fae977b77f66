"""The environment of the graph's node processes (``process_graph.node_environment``): which
settings it adds and when it leaves the user's own, and that Fast DDS really takes the
shared-memory profile (its segment mapped in the process at the profile's size, read from
/proc/<pid>/maps, against Fast DDS's 512 KiB default without it)."""
from __future__ import annotations

import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

pytest.importorskip("rclpy", reason="ROS 2 (rclpy) not on the path: source env.sh")
from bogie_bringup.allocator import GLIBC_TUNABLES  # noqa: E402
from bogie_bringup.process_graph import local_transport_profile, node_environment  # noqa: E402

OWN = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_BUILTIN_TRANSPORTS", "GLIBC_TUNABLES", "OPENBLAS_NUM_THREADS")
LOCAL = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PATH": "/usr/bin"}


def test_defaults_on_one_computer_and_the_users_own_values_win():
    env = node_environment(LOCAL)
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(local_transport_profile())
    assert env["GLIBC_TUNABLES"] == GLIBC_TUNABLES == ("glibc.malloc.mmap_threshold=33554432:"
                                                       "glibc.malloc.trim_threshold=67108864")
    assert env["OPENBLAS_NUM_THREADS"] == "1" and env["PATH"] == "/usr/bin"
    assert node_environment({**LOCAL, "FASTRTPS_DEFAULT_PROFILES_FILE": "/etc/mine.xml"})[
        "FASTRTPS_DEFAULT_PROFILES_FILE"] == "/etc/mine.xml"
    assert "FASTRTPS_DEFAULT_PROFILES_FILE" not in node_environment({**LOCAL, "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"})
    assert node_environment({**LOCAL, "GLIBC_TUNABLES": "glibc.malloc.arena_max=2"})["GLIBC_TUNABLES"] == \
        "glibc.malloc.arena_max=2"
    spread = node_environment({**LOCAL, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})
    assert "FASTRTPS_DEFAULT_PROFILES_FILE" not in spread and spread["GLIBC_TUNABLES"] == GLIBC_TUNABLES
    untuned = node_environment(LOCAL, tuned=False)
    assert {key: untuned[key] for key in OWN if key in untuned} == {"OPENBLAS_NUM_THREADS": "1"}


PARTICIPANT = """
import sys, time
import rclpy
from std_msgs.msg import String
rclpy.init(domain_id=int(sys.argv[1]))
node = rclpy.create_node("segment_probe")
node.create_publisher(String, "probe", 10)
print("ready", flush=True)
sys.stdin.readline()
"""


def shm_segments(environ: dict, domain_id: int) -> list[int]:
    """Sizes [bytes] of the Fast DDS shared-memory segments a participant started with
    ``environ`` has mapped."""
    process = subprocess.Popen([sys.executable, "-c", PARTICIPANT, str(domain_id)], env=environ, text=True,
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    try:
        assert process.stdout.readline().strip() == "ready"
        sizes = {}
        for line in Path(f"/proc/{process.pid}/maps").read_text().splitlines():
            match = re.match(r"([0-9a-f]+)-([0-9a-f]+) .* (/dev/shm/fastrtps_[0-9a-f]+)$", line)
            if match:
                sizes[match.group(3)] = sizes.get(match.group(3), 0) + int(match.group(2), 16) - int(match.group(1), 16)
        return sorted(sizes.values())
    finally:
        process.communicate("\n", timeout=30)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/<pid>/maps")
def test_fast_dds_maps_the_profiles_segment_only_with_the_profile(ros_domain_id):
    import os

    segment = int(ET.parse(local_transport_profile()).getroot().findtext(".//{*}segment_size"))
    assert segment == 32 << 20
    bare = {key: value for key, value in os.environ.items() if key not in OWN}
    bare["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    tuned, untuned = (shm_segments(node_environment(bare, tuned=flag), ros_domain_id) for flag in (True, False))
    assert tuned and max(tuned) >= segment, tuned
    assert untuned and max(untuned) < 1 << 20, untuned   # Fast DDS's default segment: 512 KiB
