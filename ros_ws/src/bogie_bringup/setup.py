"""Build script of the bogie_bringup ament_python package."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "bogie_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*.yaml") + glob("config/*.xml")),
        ("share/" + PACKAGE + "/launch", glob("launch/*.launch.xml")),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest on test/
    zip_safe=False,
    description="The bogie command line, the graph runner, configuration and launch files, the demo and its "
                "report, bogie life and bogie fleet.",
    license="Apache-2.0",
    entry_points={"console_scripts": ['bogie = bogie_bringup.cli:main']},
)
