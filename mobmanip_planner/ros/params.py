"""Parameter declaration with descriptors (description, range, read-only) for the nodes.

Numbers are declared with ``dynamic_typing`` and both an integer and a floating-point range,
so ``-p control_rate_hz:=50`` (an INTEGER on the command line) is accepted as well as ``50.0``;
rclpy still checks the range for either type, from the command line and from a params file.
The value is then converted to float here and checked once more (strings, NaN).
"""
from __future__ import annotations

import math

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor


class ParameterError(ValueError):
    """A parameter value the node cannot use; the message names the parameter."""


def declare_number(node, name: str, default: float, description: str, lo: float, hi: float,
                   unit: str = "") -> float:
    """Declare a read-only number in [lo, hi] and return its value as float."""
    text = f"{description} [{lo:g}, {hi:g}]{(' ' + unit) if unit else ''}"
    descriptor = ParameterDescriptor(
        description=text, read_only=True, dynamic_typing=True,
        floating_point_range=[FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)],
        integer_range=[IntegerRange(from_value=int(math.ceil(lo)), to_value=int(math.floor(hi)), step=1)],
    )
    value = node.declare_parameter(name, float(default), descriptor).value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"parameter '{name}' must be a number in [{lo:g}, {hi:g}], got {value!r}")
    value = float(value)
    if not lo <= value <= hi:
        raise ParameterError(f"parameter '{name}' = {value:g} is outside [{lo:g}, {hi:g}]")
    return value


def declare_string(node, name: str, default: str, description: str, choices=None) -> str:
    """Declare a read-only string parameter (optionally one of ``choices``)."""
    text = description if not choices else f"{description} (one of: {', '.join(choices)})"
    value = node.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True)).value
    if choices and value not in choices:
        raise ParameterError(f"parameter '{name}' = {value!r}: expected one of {', '.join(choices)}")
    return value


def declare_bool(node, name: str, default: bool, description: str) -> bool:
    return bool(node.declare_parameter(name, default, ParameterDescriptor(description=description,
                                                                          read_only=True)).value)
