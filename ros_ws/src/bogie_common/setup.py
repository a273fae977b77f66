"""Build script of the bogie_common ament_python package."""
from setuptools import find_packages, setup

PACKAGE = "bogie_common"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest on test/
    zip_safe=False,
    description="What the bogie nodes share: topic names and QoS profiles, parameter specs and their "
                "declaration, diagnostics, sequence-integrity rules, one-copy message arrays, joined hotspot "
                "names, steady-clock timers, the console entry point that runs a node, the kernels' thread pool "
                "and the test fixtures.",
    license="Apache-2.0",
    # The test fixtures of every package (ros_context, ros_domain_id): see pytest_plugin.py.
    entry_points={"pytest11": ["bogie_common = bogie_common.pytest_plugin"]},
)
