"""Every package.xml declares what its package imports, and nothing it does not (rosdep-complete).

`rosdep install --from-paths ros_ws/src` installs what the manifests name and nothing else, so
an import missing from a package.xml is a graph that cannot start on a system ROS 2. This test
walks each package's code and tests with ``ast`` (imports, ``importlib.import_module`` /
``pytest.importorskip`` of a literal, and "module:Class" / dotted names of workspace packages
in string literals, as graph.py's node table and cli.py's subcommand list use), maps each to
its rosdep key through ``ros_ws/rosdep_keys.yaml``, and compares with the manifest:

* code imports need ``depend`` or ``exec_depend``; imports of ``test/`` only, ``test_depend``;
* a declared key that nothing imports is reported (for ament_cmake packages, the interface
  files' field types and CMakeLists.txt's find_package / ament_export_dependencies count);
* imports without a rosdep key (pip-only) are listed in the package.xml's
  ``pip-only (no rosdep key): ...`` comment and pinned in requirements/constraints.txt.

setup.py globs that match no file are reported too (dead ``config/*.yaml`` patterns).

The packages stand in layers (``LAYERS``, bottom first): a package's code, its tests and its
package.xml name only packages below it, so the dependency direction is strictly downward and
colcon's build order has no cycle.
"""
from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "ros_ws" / "src"
TABLE = yaml.safe_load((REPO / "ros_ws" / "rosdep_keys.yaml").read_text(encoding="utf-8"))
CONSTRAINTS = REPO / "requirements" / "constraints.txt"
RUN_TAGS = ("depend", "exec_depend")
PIP_COMMENT = re.compile(r"^\s*pip-only \(no rosdep key\):(.*)$", re.S)
MODULE_STRING = re.compile(r"(\w+)(\.\w+)+(:\w+)?")
PYTEST_PLUGIN = "pytest_plugin.py"
INTERFACE_FIELD = re.compile(r"^\s*([A-Za-z]\w*)/\w+(\[\S*\])?\s+\w+", re.M)


@dataclass
class Manifest:
    """A package.xml's dependency tags, build type, pip-only comment and repeated keys."""

    name: str
    build_type: str
    tags: dict[str, set[str]] = field(default_factory=dict)
    pip_only: set[str] = field(default_factory=set)
    repeated: list[str] = field(default_factory=list)

    def declared(self, *tags: str) -> set[str]:
        return set().union(*(self.tags.get(tag, set()) for tag in tags))


def read_manifest(path: Path) -> Manifest:
    """The dependency tags, build type and pip-only comment of a package.xml (format 3)."""
    root = ET.parse(path, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))).getroot()
    manifest = Manifest(root.findtext("name"), root.findtext("export/build_type"))
    for element in root:
        if element.tag is ET.Comment:
            match = PIP_COMMENT.match(element.text or "")
            if match:
                manifest.pip_only |= set(match.group(1).split())
        elif isinstance(element.tag, str) and element.tag.endswith("depend"):
            key = element.text.strip()
            if key in manifest.tags.get(element.tag, ()):
                manifest.repeated.append(f"<{element.tag}>{key}")
            manifest.tags.setdefault(element.tag, set()).add(key)
    return manifest


def module_references(source: str, workspace: set[str]) -> set[str]:
    """Top-level names of the modules a Python source imports or names (see module doc)."""
    names = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module)
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", None))
              in ("importorskip", "import_module") and node.args and isinstance(node.args[0], ast.Constant)):
            names.add(node.args[0].value)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            match = MODULE_STRING.fullmatch(node.value)
            if match and match.group(1) in workspace:
                names.add(match.group(1))
    return {name.split(".")[0] for name in names}


@dataclass
class Imports:
    """Top-level modules a package's code and its tests import."""

    code: set[str]
    tests: set[str]


def package_imports(package_dir: Path, workspace: set[str]) -> Imports:
    """Third-party and ROS imports of the package's code (not setup.py) and of its tests:
    test/ and a ``pytest_plugin.py`` module (loaded only by pytest, through an entry point)."""
    local = {package_dir.name, "conftest"} | {p.stem for p in (package_dir / "test").glob("*.py")}
    imports = Imports(set(), set())
    for path in sorted(package_dir.rglob("*.py")):
        relative = path.relative_to(package_dir)
        if relative == Path("setup.py"):
            continue
        found = module_references(path.read_text(encoding="utf-8"), workspace)
        found -= local | set(sys.stdlib_module_names)
        is_test = relative.parts[0] == "test" or path.name == PYTEST_PLUGIN
        (imports.tests if is_test else imports.code).update(found)
    return imports


def interface_dependencies(package_dir: Path) -> set[str]:
    """Packages whose types the package's .msg/.srv files use (a ``depend`` each)."""
    used = set()
    for path in [*package_dir.glob("msg/*.msg"), *package_dir.glob("srv/*.srv")]:
        used |= {m.group(1) for m in INTERFACE_FIELD.finditer(path.read_text(encoding="utf-8"))}
    return used - {package_dir.name}


def cmake_dependencies(package_dir: Path) -> set[str]:
    """What CMakeLists.txt finds or exports: these justify a declaration of any kind."""
    cmake = package_dir / "CMakeLists.txt"
    if not cmake.exists():
        return set()
    text = cmake.read_text(encoding="utf-8")
    used = set(re.findall(r"find_package\((\w+)", text))
    for group in re.findall(r"ament_export_dependencies\(([^)]*)\)", text):
        used |= set(group.split())
    return used


def ros_packages() -> set[str]:
    """Packages of the ament index (the ROS wheels, or /opt/ros/jazzy) and of the workspace."""
    from ament_index_python.packages import get_packages_with_prefixes

    return set(get_packages_with_prefixes()) | workspace_packages()


def workspace_packages() -> set[str]:
    return {p.parent.name for p in SRC.glob("*/package.xml")}


def pinned_distributions() -> set[str]:
    lines = CONSTRAINTS.read_text(encoding="utf-8").splitlines()
    return {re.split(r"[=<>~ ]", line)[0].lower().replace("_", "-")
            for line in lines if line and not line.startswith("#")}


def manifest_problems(package_dir: Path, known_ros: set[str], table: dict = TABLE) -> list[str]:
    """What package.xml of ``package_dir`` lacks or declares needlessly; [] when complete."""
    manifest = read_manifest(package_dir / "package.xml")
    imports = package_imports(package_dir, known_ros & workspace_packages() | {package_dir.name})
    problems = [f"{tag}: declared twice" for tag in manifest.repeated]
    keys_code, keys_tests, pip_imports = set(), set(), set()

    def key_of(module: str, where: str):
        if module in table["keys"]:
            return table["keys"][module]
        if module in table["pip_only"]:
            pip_imports.add(module)
            return None
        if module in known_ros:
            return module
        problems.append(f"import {module} ({where}) has no entry in ros_ws/rosdep_keys.yaml: add its "
                        f"rosdep key (rosdistro rosdep/python.yaml) or a pip_only entry")
        return None

    for module in sorted(imports.code):
        keys_code.add(key_of(module, "code"))
    for module in sorted(imports.tests - imports.code):
        keys_tests.add(key_of(module, "tests"))
    keys_code.discard(None)
    keys_tests.discard(None)
    keys_code |= interface_dependencies(package_dir)
    cmake = cmake_dependencies(package_dir)
    run, test = manifest.declared(*RUN_TAGS), manifest.declared("test_depend")
    for key in sorted(keys_code - run):
        problems.append(f"<exec_depend>{key}</exec_depend> missing (imported by the package's code)")
    for key in sorted(keys_tests - run - test):
        problems.append(f"<test_depend>{key}</test_depend> missing (imported by test/)")
    for key in sorted(run - keys_code - cmake):
        where = "test_depend: only test/ imports it" if key in keys_tests else "nothing imports it"
        problems.append(f"<{'depend' if key in manifest.declared('depend') else 'exec_depend'}>{key}: "
                        f"declared, but {where}")
    for key in sorted(test - keys_tests - keys_code - cmake):
        problems.append(f"<test_depend>{key}: declared, but no test imports it")
    for key in sorted(test & keys_code):
        problems.append(f"<test_depend>{key}: already a run dependency (the code imports it)")
    if pip_imports != manifest.pip_only:
        problems.append(f"package.xml comment 'pip-only (no rosdep key): {' '.join(sorted(pip_imports))}' "
                        f"expected, found {' '.join(sorted(manifest.pip_only)) or 'none'}")
    return problems


def setup_globs(package_dir: Path) -> list[str]:
    """Patterns of setup.py's package_data (relative to the Python package) and glob() calls."""
    setup = package_dir / "setup.py"
    if not setup.exists():
        return []
    tree = ast.parse(setup.read_text(encoding="utf-8"))
    names = {"PACKAGE": package_dir.name}
    patterns = []
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "package_data":
            for value in node.value.values:
                patterns += [f"{package_dir.name}/{c.value}" for c in value.elts]
        elif isinstance(node, ast.Call) and getattr(node.func, "id", None) == "glob":
            patterns.append(eval(compile(ast.Expression(node.args[0]), "setup.py", "eval"), {}, names))
    return patterns


PACKAGES = sorted(p.parent.name for p in SRC.glob("*/package.xml"))

#: The workspace's packages, bottom first: each may import (code and tests) and declare only the
#: packages before it. bogie_common (node helpers, no interfaces) is below bogie_msgs, whose test
#: uses its fixtures; bogie_recording (writer, the one reader) below everything that reads bags.
LAYERS = ("bogie_common", "bogie_msgs", "bogie_recording", "bogie_fatigue", "bogie_stress",
          "bogie_dynamics", "bogie_dashboard", "bogie_bringup")


def upward_dependencies(package_dir: Path, layers: tuple[str, ...] = LAYERS) -> list[str]:
    """Workspace packages that ``package_dir`` imports or declares from its own layer or above."""
    rank = {name: index for index, name in enumerate(layers)}
    own = rank[package_dir.name]
    imports = package_imports(package_dir, set(layers))
    manifest = read_manifest(package_dir / "package.xml")
    used = {f"import {name} ({where})": name for where, names in (("code", imports.code), ("tests", imports.tests))
            for name in names if name in rank}
    used |= {f"<{tag}>{key}": key for tag, keys in manifest.tags.items() for key in keys if key in rank}
    return sorted(what for what, name in used.items() if rank[name] >= own and name != package_dir.name)


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_declares_what_the_package_imports(package):
    pytest.importorskip("ament_index_python", reason="ROS 2 not on the path: source env.sh")
    problems = manifest_problems(SRC / package, ros_packages())
    assert not problems, f"{package}/package.xml:\n  " + "\n  ".join(problems)


@pytest.mark.parametrize("package", PACKAGES)
def test_every_setup_glob_matches_a_file(package):
    dead = [p for p in setup_globs(SRC / package) if not list((SRC / package).glob(p))]
    assert not dead, f"{package}/setup.py: patterns that match no file: {dead}"


def test_the_layers_name_every_package():
    assert sorted(LAYERS) == PACKAGES, "tests/test_workspace_manifests.py LAYERS: add or remove a package"


@pytest.mark.parametrize("package", PACKAGES)
def test_dependencies_point_only_downward(package):
    upward = upward_dependencies(SRC / package)
    assert not upward, (f"{package} depends on packages of its layer or above (LAYERS: {' < '.join(LAYERS)}): "
                        f"{upward}")


def test_the_layer_check_finds_an_upward_import(tmp_path):
    """A lower package whose code imports the top package, and whose test and package.xml name
    a middle one, is reported three times; its import of the bottom package is not."""
    package = tmp_path / "low"
    (package / "low").mkdir(parents=True)
    (package / "test").mkdir()
    (package / "package.xml").write_text(
        "<package format='3'><name>low</name><exec_depend>base</exec_depend><test_depend>middle</test_depend>"
        "<export><build_type>ament_python</build_type></export></package>")
    (package / "low" / "core.py").write_text("import base.helpers\nfrom top.cli import main\n")
    (package / "test" / "test_core.py").write_text("import middle\n")
    assert upward_dependencies(package, ("base", "low", "middle", "top")) == [
        "<test_depend>middle", "import middle (tests)", "import top (code)"]


def test_pip_only_imports_are_pinned_requirements():
    pinned = pinned_distributions()
    missing = {module: entry["pip"] for module, entry in TABLE["pip_only"].items()
               if entry["pip"].lower().replace("_", "-") not in pinned}
    assert not missing, f"pip_only entries of ros_ws/rosdep_keys.yaml not in {CONSTRAINTS.name}: {missing}"


def test_the_check_finds_an_undeclared_and_an_unused_dependency(tmp_path):
    """A package importing numpy (undeclared), mcap (pip-only, no comment) and rclpy, and
    declaring python3-scipy (unused) and rclpy: each fault is named, rclpy is not."""
    package = tmp_path / "demo_pkg"
    (package / "demo_pkg").mkdir(parents=True)
    (package / "test").mkdir()
    (package / "package.xml").write_text(
        "<package format='3'><name>demo_pkg</name><exec_depend>rclpy</exec_depend>"
        "<exec_depend>python3-scipy</exec_depend><test_depend>python3-pytest</test_depend>"
        "<export><build_type>ament_python</build_type></export></package>")
    (package / "demo_pkg" / "core.py").write_text("import numpy\nimport rclpy.node\nfrom mcap.reader import x\n")
    (package / "test" / "test_core.py").write_text("import pytest\nimport demo_pkg.core\nimport yaml\n")
    problems = manifest_problems(package, {"rclpy"})
    assert problems == [
        "<exec_depend>python3-numpy</exec_depend> missing (imported by the package's code)",
        "<test_depend>python3-yaml</test_depend> missing (imported by test/)",
        "<exec_depend>python3-scipy: declared, but nothing imports it",
        "package.xml comment 'pip-only (no rosdep key): mcap' expected, found none",
    ]
