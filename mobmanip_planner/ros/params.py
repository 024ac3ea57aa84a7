"""Parameter declaration with descriptors (description, one range, read-only) for the nodes.

Each descriptor carries exactly one range, as ParameterDescriptor.msg requires (the
floating-point and integer ranges are mutually exclusive): a number has a
``floating_point_range``, a count an ``integer_range``. Numbers are declared with
``dynamic_typing`` so ``-p control_rate_hz:=50`` (an INTEGER on the command line or in a params
file) is accepted as well as ``50.0``; rclpy checks the range of a DOUBLE, and the value is
then converted to float and checked here once more (integers, strings, NaN), so every value,
whatever its type, meets the range.
"""

from __future__ import annotations

import math

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor


class ParameterError(ValueError):
    """A parameter value the node cannot use; the message names the parameter."""


def declare_number(
    node, name: str, default: float, description: str, lo: float, hi: float, unit: str = ""
) -> float:
    """Declare a read-only number in [lo, hi] and return its value as float."""
    text = f"{description} [{lo:g}, {hi:g}]{(' ' + unit) if unit else ''}"
    descriptor = ParameterDescriptor(
        description=text,
        read_only=True,
        dynamic_typing=True,
        floating_point_range=[FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)],
    )
    value = node.declare_parameter(name, float(default), descriptor).value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"parameter '{name}' must be a number in [{lo:g}, {hi:g}], got {value!r}")
    value = float(value)
    if not lo <= value <= hi:
        raise ParameterError(f"parameter '{name}' = {value:g} is outside [{lo:g}, {hi:g}]")
    return value


def declare_int(node, name: str, default: int, description: str, lo: int, hi: int) -> int:
    """Declare a read-only integer in [lo, hi]."""
    descriptor = ParameterDescriptor(
        description=f"{description} [{lo}, {hi}]",
        read_only=True,
        integer_range=[IntegerRange(from_value=int(lo), to_value=int(hi), step=1)],
    )
    value = node.declare_parameter(name, int(default), descriptor).value
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ParameterError(f"parameter '{name}' must be an integer in [{lo}, {hi}], got {value!r}")
    return int(value)


def declare_string(node, name: str, default: str, description: str, choices=None) -> str:
    """Declare a read-only string parameter (optionally one of ``choices``)."""
    text = description if not choices else f"{description} (one of: {', '.join(choices)})"
    value = node.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True)).value
    if not isinstance(value, str):
        raise ParameterError(f"parameter '{name}' must be a string, got {value!r}")
    if choices and value not in choices:
        raise ParameterError(f"parameter '{name}' = {value!r}: expected one of {', '.join(choices)}")
    return value


def declare_bool(node, name: str, default: bool, description: str) -> bool:
    value = node.declare_parameter(
        name, default, ParameterDescriptor(description=description, read_only=True)
    ).value
    if not isinstance(value, bool):
        raise ParameterError(f"parameter '{name}' must be true or false, got {value!r}")
    return value
