"""Build script of the bogie_dashboard ament_python package."""
from setuptools import find_packages, setup

PACKAGE = "bogie_dashboard"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["assets/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest on test/
    zip_safe=False,
    description="The live damage dashboard: bounded state, access policy, HTTP/SSE server, page assets "
                "and dashboard_node.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["dashboard_node = bogie_dashboard.dashboard_node:main"]},
)
