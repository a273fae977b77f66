"""Build script of the bogie_recording ament_python package."""
from setuptools import find_packages, setup

PACKAGE = "bogie_recording"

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
    description="MCAP recording the way rosbag2 records (bag writer, metadata, recover, recorder_node) "
                "and the one tolerant bag reader every package uses.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["recorder_node = bogie_recording.recorder_node:main"]},
)
