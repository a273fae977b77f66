"""The console entry point of every bogie node (``ros2 run <package> <node>``).

``run_node(NodeClass, "name")`` builds the node and spins it with a single-threaded executor
(rclpy's SingleThreadedExecutor, or its EventsExecutor: ``make_executor``) until SIGINT /
SIGTERM (rclpy's own handlers shut the context down; a first SIGINT ends the node between
callbacks, not inside one: :func:`interrupt_between_callbacks`) or, for a finite source (a node whose
``finished`` attribute becomes true), until it has finished and its reliable subscribers
have acknowledged the last messages. The node's ``destroy_node`` does its own shutdown
work (a checkpoint, a bag's summary) and always runs. The ``--params-file`` files and
``-p`` values of the command line are checked against the node's ``PARAMETERS`` before
rclpy reads them (:mod:`bogie_common.parameters`). A bad parameter file or value, or a bad
parameter or input reported by the node as a ``ValueError`` while it is built, becomes one
line ``<name>: error: ...`` on stderr and exit status 2.

DDS discovery stays on this computer unless the environment says otherwise
(:func:`localhost_discovery_by_default`).

A ``companion`` (``bogie_bringup.node_process``: the graph across processes) is made from
the built node, ticked after every spin, and, while its ``stay`` is true, keeps a finished
source spinning until a signal ends the process.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
from typing import Callable

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation

from .parameters import ParameterFileError, check_ros_arguments

RCLError = rclpy_implementation.RCLError

FLUSH_TIMEOUT_S = 5.0   # how long a finished source waits for its last messages to be acknowledged
#: The longest wait of a spin with a companion, which is ticked after every spin [s]. A spin
#: of rclpy's EventsExecutor that ends without an event costs 60-140 us of CPU whatever its
#: timeout (one that ends with an event about 25 us): 0.01 s made a node process waiting for
#: blocks of 10 ms pay one such spin per block.
COMPANION_SPIN_S = 0.05


#: The executors a node or a graph can be spun by (``make_executor``).
EXECUTORS = ("events", "multi", "single")
#: The executor of the graph runner's nodes (``bogie run``, in one process and across
#: processes); a node's own console entry point keeps rclpy's SingleThreadedExecutor.
GRAPH_EXECUTOR = "events"


def make_executor(kind: str, context=None):
    """A new executor of ``kind`` for ``context`` (None: rclpy's default context).

    "single": rclpy's SingleThreadedExecutor, whose wait set is rebuilt in Python on every
    spin; "events": rclpy's EventsExecutor (``rclpy.experimental``: the wait and the dispatch
    in C++, one thread, callbacks in the order their events arrived), which bench/bench_graph.py
    measured to take less CPU per block; "multi": rclpy's MultiThreadedExecutor (a thread pool;
    under the GIL its threads contend: for callbacks that block, not for speed).
    """
    if kind == "events":
        # What rclpy.experimental.EventsExecutor() makes, without its faulthandler.enable(), which
        # needs sys.stderr to be a file (not under pytest's capture: io.UnsupportedOperation).
        context = context if context is not None else rclpy.get_default_context()
        executor = rclpy_implementation.EventsExecutor(context)
        context.on_shutdown(executor.wake)
        return executor
    if kind == "multi":
        return MultiThreadedExecutor(context=context)
    if kind == "single":
        return SingleThreadedExecutor(context=context)
    raise ValueError(f"executor: {kind!r} is not one of {EXECUTORS}")


def localhost_discovery_by_default() -> str:
    """Bind DDS discovery to this host unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is set.

    Nobody on the train network can then publish into the graph or read it; set
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (with ``ROS_STATIC_PEERS`` as needed) to
    spread a graph over several computers. Call it before ``rclpy.init``; returns the
    range in force.
    """
    return os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def interrupt_between_callbacks(on_first: Callable[[], None] | None = None):
    """Make a first SIGINT stop the node between callbacks; returns the handler it replaced.

    rclpy's SIGINT handler (installed by ``rclpy.init``) shuts the contexts down and then calls
    the handler it found, Python's, which by default raises KeyboardInterrupt wherever the main
    thread is: inside a callback too, between the fatigue monitor's rainflow push and its
    bookkeeping, and the checkpoint ``destroy_node`` then writes would hold half a block.
    This handler, installed before ``rclpy.init``, does nothing on the first SIGINT (the
    shutdown rclpy already did ends the spin loop once the callback has returned) and raises
    KeyboardInterrupt on the second, for a node stuck in a callback. SIGTERM needs nothing:
    rclpy does not pass it on to Python's default action. Call it from the main thread.

    A loop that spins a Context of its own (the graph runner's), for which rclpy installs no
    handler, passes ``on_first``: the first SIGINT calls it (to note a stop the loop acts on
    between callbacks) instead of doing nothing.
    """
    interrupts = 0

    def on_sigint(signum, frame):
        nonlocal interrupts
        interrupts += 1
        if interrupts > 1:
            raise KeyboardInterrupt
        if on_first is not None:
            on_first()

    return signal.signal(signal.SIGINT, on_sigint)


def run_node(node_class, name: str, args=None, companion=None, executor: str = "single") -> int:
    """Build ``node_class()``, spin it as described above with an ``executor`` of EXECUTORS;
    returns the exit status."""
    try:
        check_ros_arguments(sys.argv if args is None else args, name, getattr(node_class, "PARAMETERS", ()))
    except ParameterFileError as error:
        print(f"{name}: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 2
    localhost_discovery_by_default()
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous_sigint = interrupt_between_callbacks() if in_main_thread else None
    rclpy.init(args=args)
    node = None
    try:
        node = node_class()
        executor = make_executor(executor)
        executor.add_node(node)
        helper = companion(node) if companion is not None else None
        while rclpy.ok() and (not getattr(node, "finished", False) or (helper is not None and helper.stay)):
            try:
                executor.spin_once(timeout_sec=0.1 if helper is None else COMPANION_SPIN_S)
            except RCLError:
                # A signal can shut the context down between rclpy.ok() and the wait set
                # being built: that is a shutdown, not a failure.
                if rclpy.ok():
                    raise
                break
            if helper is not None:
                helper.tick()
        if getattr(node, "finished", False) and rclpy.ok():
            for publisher in node.publishers:
                publisher.wait_for_all_acked(Duration(seconds=FLUSH_TIMEOUT_S))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as error:
        print(f"{name}: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        if in_main_thread:
            signal.signal(signal.SIGINT, previous_sigint)
    return 0
