"""ROS parameter declarations derived from the model's parameter schema.

The schema (:mod:`rail_mem_sim.model.params`) is the one source of truth: names, units,
defaults, ranges and descriptions of the ROS parameters all come from it.
"""
from __future__ import annotations

import math
from typing import Any, Iterable, Mapping

import yaml
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.node import Node
from rclpy.parameter import Parameter as RosParameter

from rail_mem_sim.model.params import DISCRETISATION_KEYS, Parameter, iter_schema

_ROS_TYPES = {'float': ParameterType.PARAMETER_DOUBLE,
              'int': ParameterType.PARAMETER_INTEGER,
              'str': ParameterType.PARAMETER_STRING}


def is_read_only(p: Parameter) -> bool:
    """True for parameters fixed for the lifetime of the node."""
    return p.name in DISCRETISATION_KEYS


def when_applied(p: Parameter) -> str:
    """When a change of this parameter takes effect in sim_node, in words."""
    if is_read_only(p):
        return 'read-only while the node runs'
    if p.runtime_mutable:
        return 'takes effect at once, without a restart'
    return 'takes effect at the next reset'


def descriptor(p: Parameter) -> ParameterDescriptor:
    """A ParameterDescriptor carrying the unit, range and mutability of a schema parameter."""
    unit = f' [{p.unit}]' if p.unit else ''
    desc = ParameterDescriptor(
        name=p.name, type=_ROS_TYPES[p.kind],
        description=f'{p.description}{unit}; {when_applied(p)}',
        additional_constraints=f'allowed: {p.range_text()}',
        read_only=is_read_only(p))
    lo = -math.inf if p.minimum is None else p.minimum
    hi = math.inf if p.maximum is None else p.maximum
    # ROS ranges are inclusive; open bounds are enforced by the schema validation.
    if p.kind == 'float':
        desc.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    elif p.kind == 'int' and p.minimum is not None and p.maximum is not None:
        desc.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    return desc


def declare_model_parameters(node: Node, config: Mapping[str, Any]) -> None:
    """Declare every schema parameter on ``node``, with ``config`` as the defaults."""
    for p in iter_schema():
        node.declare_parameter(p.name, config[p.name], descriptor(p))


def model_values(params: Iterable[RosParameter]) -> dict[str, Any]:
    """Schema-keyed values of the given ROS parameters (others are left out)."""
    names = {p.name for p in iter_schema()}
    return {p.name: p.value for p in params if p.name in names}


def yaml_text(value: Any) -> str:
    """A parameter value as one line of YAML (what RunInfo carries)."""
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix('...').strip()
