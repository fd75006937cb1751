"""Shared rclpy plumbing of the nodes: QoS profiles, message classes, parameter descriptors, main loop."""

from __future__ import annotations

import importlib
import logging
import signal
import sys

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from vtwin_recording import topics as T

LOG = logging.getLogger(__name__)

# /vessel/description and /trial: the last message reaches late joiners (monitor, recorder, viewer)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
# periodic data: reliable (a recorder must not lose samples) and deep: at depth 1000 a 20x run (400 Hz per
# topic) lost poses to a plain subscriber on the 2-core development machine (the readers' history
# overflows while the processes share two cores); docs/ros.md
DATA = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5000, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.VOLATILE)

LATCHED_TOPICS = T.LATCHED_TOPICS  # the schema's (vtwin_recording.topics)
READY = "ready:"  # a node logs a line starting with this once its subscriptions exist (vtwin_bringup.launcher)


def msg_class(typename: str):
    """The Python class of a ROS message type name such as ``sensor_msgs/msg/Imu``."""
    try:
        pkg, kind, name = typename.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ValueError, ImportError, AttributeError):
        raise ValueError(f"unknown message type {typename!r} (expected package/msg/Name with the package "
                         "installed)") from None


def float_param(description: str, lo: float, hi: float, *, read_only: bool = False, step: float = 0.0):
    return ParameterDescriptor(description=description, read_only=read_only,
                               floating_point_range=[FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                                        step=float(step))])


def int_param(description: str, lo: int, hi: int, *, read_only: bool = False):
    return ParameterDescriptor(description=description, read_only=read_only,
                               integer_range=[IntegerRange(from_value=int(lo), to_value=int(hi), step=1)])


def text_param(description: str, *, read_only: bool = False):
    return ParameterDescriptor(description=description, read_only=read_only)


def steady_clock():
    """A steady clock for timers that must run while simulation time stands still (``use_sim_time``
    before the first /clock, or after the last): graph discovery, liveness checks."""
    from rclpy.clock import Clock, ClockType

    return Clock(clock_type=ClockType.STEADY_TIME)


def stamp_ns(stamp) -> int:
    """builtin_interfaces/Time -> int ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def run(node_factory, argv=None) -> int:
    """rclpy.init, build the node, spin until it says ``done`` or Ctrl-C/SIGTERM, clean shutdown.

    The node may define ``done`` (bool attribute) and ``close()`` (called once on the way out).
    Returns the process exit code (0, or 2 on a user-input error raised by the factory).
    """
    from rclpy.exceptions import ParameterException
    from vtwin.base.errors import VtwinError

    args = list(argv if argv is not None else sys.argv)
    own = args[1:args.index("--ros-args")] if "--ros-args" in args else args[1:]
    if "-h" in own or "--help" in own:
        return _print_parameters(node_factory, args[0] if args else "node")
    try:
        rclpy.init(args=args)
    except RuntimeError as exc:  # rclpy's UnknownROSArgsError and kin: one line, not a traceback
        print(f"error: {exc}; node arguments are ROS arguments: --ros-args -p name:=value (list them with "
              "--help)", file=sys.stderr)
        return 2
    stop = {"flag": False}

    def on_term(signum, frame):
        stop["flag"] = True

    signal.signal(signal.SIGTERM, on_term)
    node = None
    code = 0
    try:
        node = node_factory()
        # one executor for the node's life: rclpy.spin_once() adds and removes the node on every call,
        # which rebuilds the wait set each time and caps a node at a few thousand messages per second
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stop["flag"] and not getattr(node, "done", False):
            executor.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (VtwinError, ValueError, ParameterException) as exc:  # ParameterException: a value out of its range
        print(f"error: {exc}", file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if close is not None:
                try:
                    close()
                except Exception as exc:  # report, still shut down cleanly
                    print(f"error while closing {node.get_name()}: {exc}", file=sys.stderr)
                    code = code or 1
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


def _print_parameters(node_factory, prog: str) -> int:
    """``--help`` of a node command: its parameters with defaults, ranges and descriptions; exit code 0."""
    rclpy.init(args=[prog])
    try:
        node = node_factory()
        try:
            names = sorted(node._parameters)  # noqa: SLF001 -- every declared parameter
            descs = node.describe_parameters(names)
            print(f"usage: {prog} [--ros-args -p name:=value ...]\n\nparameters of node {node.get_name()}:")
            for name, d in zip(names, descs):
                value = node.get_parameter(name).value
                rng = ""
                for r in (*d.floating_point_range, *d.integer_range):
                    rng = f" [{r.from_value:g}, {r.to_value:g}]"
                ro = " (read-only)" if d.read_only else ""
                print(f"  {name} = {value!r}{rng}{ro}" + (f"\n      {d.description}" if d.description else ""))
        finally:
            close = getattr(node, "close", None)
            if close is not None:
                close()
            node.destroy_node()
    finally:
        if rclpy.ok():
            rclpy.shutdown()
    return 0
