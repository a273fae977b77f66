"""Declare a node's parameters from its :class:`~bogie_common.parameters.ParameterSpec` list.

One idiom for every bogie node: ``values = declare_parameters(self, self.PARAMETERS)``.

Each parameter is declared read-only (``ros2 param set`` is refused: the nodes build
their models, tables and files once at start and apply no change at run time), with its
description, its range (``integer_range`` / ``floating_point_range``) and its choices
(``additional_constraints``), so ``ros2 param describe`` tells the truth. Before
declaring, the values the node was given (parameter files, ``-p``, in-process
``parameter_overrides``; rclpy keeps them in ``Node._parameter_overrides``) are checked
against the specs: an unknown name, a wrong type or a value out of range is a
``ValueError`` (one line, exit status 2 from ``run_node``), and an integer given for a
double is converted instead of rclpy's InvalidParameterTypeException.
"""
from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.parameter import Parameter

from .parameters import ParameterSpec, check_values

_ROS_TYPES = {"bool": Parameter.Type.BOOL, "integer": Parameter.Type.INTEGER,
              "double": Parameter.Type.DOUBLE, "string": Parameter.Type.STRING,
              "bool_array": Parameter.Type.BOOL_ARRAY, "integer_array": Parameter.Type.INTEGER_ARRAY,
              "double_array": Parameter.Type.DOUBLE_ARRAY, "string_array": Parameter.Type.STRING_ARRAY}


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """The read-only ParameterDescriptor of ``spec`` (description, range, choices)."""
    d = ParameterDescriptor(description=spec.description, read_only=True)
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(repr(c) for c in spec.choices)
    if spec.low is not None and spec.type == "integer":
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=0)]
    elif spec.low is not None and spec.type == "double":
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                     to_value=float(spec.high), step=0.0)]
    return d


def declare_parameters(node, specs) -> dict:
    """Check the node's given values against ``specs``, declare every spec; returns
    ``{name: value}``."""
    overrides = node._parameter_overrides  # rclpy: --params-file, -p and parameter_overrides
    types = {spec.name: spec.type for spec in specs}
    given = check_values(node.get_name(), specs, {n: _given_value(p, types.get(n, "")) for n, p in overrides.items()})
    empty = {name for name, value in given.items() if value == []}
    for name, value in given.items():
        if name in empty:
            overrides.pop(name)   # an empty array cannot be an rclpy override: declared empty below
        elif name not in ("use_sim_time",):
            overrides[name] = Parameter(name, value=value)  # e.g. an int given for a double
    values = {}
    for spec in specs:
        default = spec.default
        if spec.name in empty or isinstance(default, (list, tuple)) and not default:
            default = _ROS_TYPES[spec.type]  # an empty array cannot be declared with a value
        value = node.declare_parameter(spec.name, default, descriptor(spec)).value
        values[spec.name] = list(value) if spec.type.endswith("_array") and value is not None \
            else ([] if spec.type.endswith("_array") else value)
    return values


def _given_value(parameter: Parameter, spec_type: str):
    """A given parameter's value; ``[]`` for an array parameter that came without a type: rcl
    reads an empty YAML sequence (``topics: []`` in a parameter file) as NOT_SET, None."""
    if parameter.type_ == Parameter.Type.NOT_SET and spec_type.endswith("_array"):
        return []
    return parameter.value
