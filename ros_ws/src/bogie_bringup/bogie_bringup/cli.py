"""The ``bogie`` command line: one entry point, subcommands contributed by the packages.

Each package that offers subcommands has a module with ``register(subparsers)``
which adds an argparse group and sets ``func(args) -> int`` on every parser.
Errors the user can fix (a ValueError from any library: a bad file, a bad
parameter) become one line ``bogie: error: ...`` on stderr and exit status 2,
without a traceback; a run that did not end in time (``--timeout``) is one such
line with status 1.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# Modules contributing subcommand groups, in the order shown by --help.
SUBCOMMAND_MODULES = (
    "bogie_dynamics.cli",
    "bogie_stress.cli",
    "bogie_stress.frame_model.cli",
    "bogie_bringup.run_cli",
    "bogie_bringup.life_cli",
    "bogie_bringup.fleet.cli",
    "bogie_bringup.demo",
    "bogie_recording.bag_cli",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bogie",
        description="On-line fatigue monitoring of railway bogie frames (ROS 2 Jazzy).",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ValueError as error:
        message = " ".join(str(error).split())  # one line
        print(f"bogie: error: {message}", file=sys.stderr)
        return 2
    except TimeoutError as error:
        print(f"bogie: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("bogie: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
