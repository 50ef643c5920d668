"""ROS parameters from dataclass fields: one definition gives a node its parameters, their
descriptions and ranges, the launcher its parameter file and the direct engine its values.

`param()` is pure (a dataclass field with metadata); `descriptor()` builds the rcl_interfaces
ParameterDescriptor a node declares it with, so `ros2 param describe`, or any client of the
node's describe_parameters service, shows what each one means, and set_parameters refuses
values out of range. Every parameter is read-only: the run's parameters do not change while
it runs.
"""

from __future__ import annotations

from dataclasses import field, fields
from typing import Any


def param(default: object, description: str, lo: float | None = None,
          hi: float | None = None) -> Any:
    return field(default=default, metadata={"description": description, "range": (lo, hi)})


def descriptor(name: str, value: object, description: str, lo: float | None = None,
               hi: float | None = None) -> Any:
    from rcl_interfaces.msg import (
        FloatingPointRange,
        IntegerRange,
        ParameterDescriptor,
        ParameterType,
    )

    kind = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
            float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
            list: ParameterType.PARAMETER_STRING_ARRAY}[type(value)]
    d = ParameterDescriptor(name=name, type=kind, description=description, read_only=True)
    if lo is not None and hi is not None:
        if kind == ParameterType.PARAMETER_INTEGER:
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        elif kind == ParameterType.PARAMETER_DOUBLE:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                         to_value=float(hi), step=0.0)]
    return d


def declare(node: Any, name: str, default: object, description: str,
            lo: float | None = None, hi: float | None = None, value: object = None) -> object:
    """Declare one parameter on `node`, typed after `default`, with its descriptor; `value`
    (if given) is the initial value, which a parameter file or -p still overrides. The value
    the node ends up with."""
    if value is None:
        value = default
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    node.declare_parameter(name, value, descriptor(name, default, description, lo, hi))
    return node.get_parameter(name).value


def declare_all(node: Any, cls: type, values: dict[str, object]) -> dict[str, object]:
    """Declare every field of dataclass `cls` on `node` (value from `values`, else the
    field's default) with its description and range; the declared values, by name."""
    out = {}
    for f in fields(cls):
        lo, hi = f.metadata.get("range", (None, None))
        out[f.name] = declare(node, f.name, f.default, f.metadata.get("description", ""),
                              lo, hi, values.get(f.name))
    return out
