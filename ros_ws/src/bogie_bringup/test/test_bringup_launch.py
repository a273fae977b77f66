"""The XML launch files, checked without ros2 launch (not installable from PyPI here).

A small reader evaluates launch/*.launch.xml the way launch_ros would for the substitutions
and actions they use (arg, group, push-ros-namespace, include, node, param, set_env (scoped
by its group); $(var), $(find-pkg-share), $(equals), $(env NAME default), if/unless);
anything else fails the test so the reader grows with the files. For each scenario
(argument values) it checks that every node's package and executable is an installed entry
point (lib/<package>/<exec> of the package's prefix, what launch runs), that every
parameter file exists, and then builds each node in-process with the same namespace, name
and parameter file: every parameter the file's section for that node and the launch file's
own <param> set must be declared by the node and must reach it (a section that does not
match the node's namespace is caught). Every launched node gets the environment ``bogie
run`` gives its node processes.
"""
from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path

import pytest
import yaml

rclpy = pytest.importorskip("rclpy", reason="ROS 2 (rclpy) not on the path: source env.sh")
from ament_index_python.packages import get_package_prefix, get_package_share_directory  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from bogie_bringup.graph import NODE_CLASSES, node_class  # noqa: E402
from bogie_bringup.params_file import node_parameters  # noqa: E402

LAUNCH_DIR = Path(__file__).resolve().parents[1] / "launch"
SAMPLE_BAG = Path(__file__).resolve().parents[4] / "bags" / "samples" / "indentation_50kmh"
SUBSTITUTION = re.compile(r"\$\(([a-z-]+)((?:[^()]|\$\([^()]*\))*)\)")


@dataclass
class LaunchedNode:
    """A node a launch file starts: package, executable, name, namespace and parameters."""

    package: str
    executable: str
    name: str
    namespace: str
    params_files: list[str] = field(default_factory=list)
    params: dict = field(default_factory=dict)
    env: dict = field(default_factory=dict)   # what the launch file's set_env actions set for it


class LaunchReader:
    """Evaluates a launch file's actions into the nodes it would start."""

    def __init__(self, environ: dict | None = None):
        self.nodes: list[LaunchedNode] = []
        self.environ = dict(os.environ if environ is None else environ)   # what $(env ...) reads
        self.env: dict = {}   # set by set_env in the current scope

    def substitute(self, text: str, args: dict) -> str:
        def one(match):
            kind, rest = match.group(1), self.substitute(match.group(2).strip(), args)
            if kind == "var":
                if rest not in args:
                    raise AssertionError(f"$(var {rest}): argument not declared or without a value")
                return args[rest]
            if kind == "find-pkg-share":
                return get_package_share_directory(rest)
            if kind == "equals":
                left, right = rest.split()
                return "true" if left == right else "false"
            if kind == "env":
                name, _, default = rest.partition(" ")
                return {**self.environ, **self.env}.get(name, default.strip())
            raise AssertionError(f"substitution $({kind} ...) is not understood by this test: extend LaunchReader")

        previous = None
        while previous != text:
            previous, text = text, SUBSTITUTION.sub(one, text)
        return text

    def enabled(self, element, args) -> bool:
        for attribute, wanted in (("if", "true"), ("unless", "false")):
            if attribute in element.attrib:
                value = self.substitute(element.get(attribute), args).lower()
                assert value in ("true", "false"), f"{attribute}={value!r}: not a boolean"
                if value != wanted:
                    return False
        return True

    def read(self, path: Path, given: dict, namespace: str = "") -> list[LaunchedNode]:
        root = ET.parse(path).getroot()
        assert root.tag == "launch", f"{path}: root element {root.tag}"
        args = {}
        for element in root.findall("arg"):
            name = element.get("name")
            assert element.get("description"), f"{path}: argument {name} has no description"
            if name in given:
                args[name] = given[name]
            elif "default" in element.attrib:
                args[name] = self.substitute(element.get("default"), args)
        unknown = set(given) - {e.get("name") for e in root.findall("arg")}
        assert not unknown, f"{path}: no such arguments {unknown}"
        self._actions(root, path, args, namespace)
        return self.nodes

    def _actions(self, parent, path, args, namespace) -> str:
        for element in parent:
            if element.tag == "arg" or not self.enabled(element, args):
                continue
            if element.tag == "group":
                outer = dict(self.env)
                self._actions(element, path, args, namespace)
                self.env = outer
            elif element.tag == "set_env":
                self.env[element.get("name")] = self.substitute(element.get("value"), args)
            elif element.tag == "push-ros-namespace":
                pushed = self.substitute(element.get("namespace"), args)
                namespace = (pushed if pushed.startswith("/") else f"{namespace}/{pushed}").rstrip("/")
            elif element.tag == "include":
                included = Path(self.substitute(element.get("file"), args))
                given = {a.get("name"): self.substitute(a.get("value"), args) for a in element.findall("arg")}
                LaunchReader.read(self, included, given, namespace)
            elif element.tag == "node":
                self.nodes.append(self._node(element, args, namespace))
            else:
                raise AssertionError(f"{path}: action <{element.tag}> is not understood by this test")
        return namespace

    def _node(self, element, args, namespace) -> LaunchedNode:
        node = LaunchedNode(element.get("pkg"), element.get("exec"), element.get("name"), namespace or "/",
                            env=dict(self.env))
        for param in element.findall("param"):
            if "from" in param.attrib:
                node.params_files.append(self.substitute(param.get("from"), args))
            else:
                node.params[param.get("name")] = yaml.safe_load(self.substitute(param.get("value"), args))
        return node


def launched(name: str, environ: dict | None = None, **given) -> list[LaunchedNode]:
    return LaunchReader(environ).read(LAUNCH_DIR / name, given)


def console_script(package: str, executable: str) -> str:
    """The ``module:function`` of the installed console script, after checking launch can run it."""
    path = Path(get_package_prefix(package)) / "lib" / package / executable
    assert path.is_file() and os.access(path, os.X_OK), f"{package}/{executable}: no executable at {path}"
    scripts = {e.name: e.value for e in entry_points(group="console_scripts") if e.dist.name == package}
    assert executable in scripts, f"{package} has no console script {executable}: {sorted(scripts)}"
    return scripts[executable]


def check_node(launched_node: LaunchedNode, domain_id: int, test_overrides: dict) -> None:
    """Build the node as launch would and check each parameter set for it (module doc)."""
    target = console_script(launched_node.package, launched_node.executable)
    assert launched_node.executable in NODE_CLASSES, f"{launched_node.executable}: not a node of graph.NODE_CLASSES"
    assert NODE_CLASSES[launched_node.executable].split(":")[0] == target.split(":")[0], (
        f"{launched_node.executable}: console script {target} and node class {NODE_CLASSES[launched_node.executable]}")
    for path in launched_node.params_files:
        assert Path(path).is_file(), f"{launched_node.name}: parameter file {path} does not exist"
    wanted = {}
    for path in launched_node.params_files:
        wanted.update(node_parameters(path, launched_node.name))
    wanted.update(launched_node.params)
    args = ["--ros-args"] + [a for path in launched_node.params_files for a in ("--params-file", path)]
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=domain_id, args=args)
    node = None
    try:
        overrides = [Parameter(k, value=v) for k, v in {**launched_node.params, **test_overrides}.items()]
        node = node_class(launched_node.executable)(context=context, namespace=launched_node.namespace,
                                                    parameter_overrides=overrides)
        assert node.get_fully_qualified_name() == f"{launched_node.namespace.rstrip('/')}/{launched_node.name}"
        undeclared = [key for key in wanted if not node.has_parameter(key)]
        assert not undeclared, f"{launched_node.name}: parameters set but not declared: {undeclared}"
        lost = {key: (value, node.get_parameter(key).value) for key, value in wanted.items()
                if key not in test_overrides and node.get_parameter(key).value != value}
        assert not lost, f"{launched_node.name}: parameters that did not reach the node (set, got): {lost}"
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.shutdown(context=context)


def start_overrides(name: str, tmp_path: Path) -> dict:
    """What a test must change so a node can start here: no bag in the repository, any free port."""
    return {"recorder_node": {"output_dir": str(tmp_path)}, "dashboard_node": {"port": 0}}.get(name, {})


SCENARIOS = {
    "simulated, root namespace": ("monitor.launch.xml", {}),
    "replay in a namespace, dashboard": ("monitor.launch.xml", {"namespace": "trailing", "source": "replay",
                                                                "replay_file": str(SAMPLE_BAG), "dashboard": "true"}),
    "two bogies": ("two_bogies.launch.xml", {}),
    "two bogies, dashboard": ("two_bogies.launch.xml", {"dashboard": "true"}),
}


@pytest.mark.parametrize("scenario", sorted(SCENARIOS))
def test_every_launched_node_is_an_entry_point_and_gets_declared_parameters(scenario, small_table, ros_domain_id,
                                                                            tmp_path):
    name, given = SCENARIOS[scenario]
    nodes = launched(name, table_path=str(small_table), **given)
    for launched_node in nodes:
        check_node(launched_node, ros_domain_id, start_overrides(launched_node.name, tmp_path))


def test_monitor_starts_the_chosen_source_and_the_optional_parts():
    def names(**given):
        return sorted(f"{n.namespace.rstrip('/')}/{n.name}" for n in launched("monitor.launch.xml", table_path="t.npz",
                                                                             **given))

    assert names() == ["/dynamics_node", "/fatigue_node", "/recorder_node", "/stress_node"]
    assert names(namespace="leading", source="replay", record="false", dashboard="true") == [
        "/leading/dashboard_node", "/leading/fatigue_node", "/leading/replay_node", "/leading/stress_node"]


def test_two_bogies_has_one_source_and_one_recorder_and_a_chain_per_bogie():
    nodes = {f"{n.namespace.rstrip('/')}/{n.name}": n for n in launched("two_bogies.launch.xml", table_path="t.npz")}
    assert sorted(nodes) == ["/dynamics_node", "/leading/fatigue_node", "/leading/stress_node", "/recorder_node",
                             "/trailing/fatigue_node", "/trailing/stress_node"]
    assert nodes["/dynamics_node"].params["bogie"] == "leading,trailing"
    with_dashboard = {n.name: n for n in launched("two_bogies.launch.xml", table_path="t.npz", dashboard="true")}
    assert with_dashboard["dashboard_node"].namespace in ("", "/")
    assert with_dashboard["dashboard_node"].params["bogies"] == "leading,trailing"


def test_the_check_catches_an_undeclared_parameter_and_a_section_of_another_namespace(
        tmp_path, ros_domain_id, small_table):
    """The check can fail: a misspelt key is refused (by the node itself, with the nearest
    name), and a section keyed ``stress_node`` (root namespace only, rcl's rule) for a node
    in /leading is reported."""
    def check(text):
        params = tmp_path / "params.yaml"
        params.write_text(text)
        check_node(LaunchedNode("bogie_stress", "stress_node", "stress_node", "/leading", [str(params)],
                                {"table_path": str(small_table)}), ros_domain_id, {})

    with pytest.raises(ValueError, match=r"measur: unknown parameter of stress_node; did you mean measure\?"):
        check("/**/stress_node:\n  ros__parameters:\n    measur: von_mises\n")
    with pytest.raises(AssertionError, match=r"did not reach the node.*'measure': \('von_mises', 'signed_von_mises'\)"):
        check("stress_node:\n  ros__parameters:\n    measure: von_mises\n")
    check("/**/stress_node:\n  ros__parameters:\n    measure: von_mises\n")


def test_launch_files_are_installed():
    share = Path(get_package_share_directory("bogie_bringup")) / "launch"
    assert sorted(p.name for p in share.glob("*.launch.xml")) == sorted(p.name for p in LAUNCH_DIR.glob("*.launch.xml"))


@pytest.mark.parametrize("name", ["monitor.launch.xml", "two_bogies.launch.xml"])
def test_every_launched_node_gets_the_graph_runners_transport_and_allocator_unless_the_user_set_their_own(name):
    """As ``bogie run``'s node processes (``process_graph.node_environment``): the installed
    shared-memory profile and the allocator's GLIBC_TUNABLES; a user's own values win, and
    ``local_transport:=false`` leaves Fast DDS's defaults."""
    from bogie_bringup.allocator import GLIBC_TUNABLES
    from bogie_bringup.process_graph import local_transport_profile, node_environment

    bare = {k: v for k, v in os.environ.items() if k not in ("FASTRTPS_DEFAULT_PROFILES_FILE", "GLIBC_TUNABLES")}
    runner = node_environment({**bare, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    for node in launched(name, environ=bare, table_path="t.npz"):
        assert node.env == {key: runner[key] for key in ("FASTRTPS_DEFAULT_PROFILES_FILE", "GLIBC_TUNABLES")}, node
    profile = local_transport_profile()
    assert runner["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(profile) and runner["GLIBC_TUNABLES"] == GLIBC_TUNABLES
    shm = ET.parse(profile).getroot().find(".//{*}transport_descriptor")
    assert shm.findtext("{*}type") == "SHM" and int(shm.findtext("{*}segment_size")) >= 8 * 1000 * 1000 * 2
    own = {**bare, "FASTRTPS_DEFAULT_PROFILES_FILE": "/etc/mine.xml", "GLIBC_TUNABLES": "glibc.malloc.arena_max=2"}
    for node in launched(name, environ=own, table_path="t.npz"):
        assert node.env == {key: own[key] for key in ("FASTRTPS_DEFAULT_PROFILES_FILE", "GLIBC_TUNABLES")}
    for node in launched(name, environ=bare, table_path="t.npz", local_transport="false"):
        assert node.env == {"GLIBC_TUNABLES": GLIBC_TUNABLES}, node
