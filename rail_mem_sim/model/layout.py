"""Where the wheels sit in the moving frame, and the mesh sized from them (docs/THEORY.md §11).

The leading wheel is at ``r = 0``; every other wheel at ``r_i = -(its distance behind the
leading wheel)`` (``r_i <= 0``, leading first): for a half car ``0, -2 l_w, -2 l_c, -2 l_c - 2
l_w``, and car ``j`` of a train ``j L_car`` further back. Wheel ``i`` is at track position
``x_i = s + r_i``. Every ``r_i`` must be a mesh node.

The mesh (``mesh.length = 0`` and ``mesh.elements = 0``: automatic) has elements of
:data:`ELEMENT_LENGTH` and reaches :data:`MARGIN` ahead of the leading and behind the last
wheel: for one wheel exactly the paper's 60 m of 600 elements with the wheel at the middle node.
An explicit ``mesh.length`` is centred on the wheels (to the nearest node) and must leave at
least :func:`required_margin` on each side.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from .params import ConfigError

#: Element length of the automatic mesh (m): the paper's 60 m / 600 elements.
ELEMENT_LENGTH = 0.1
#: Mesh beyond the outer wheels of the automatic mesh (m): the paper's 30 m on each side.
MARGIN = 30.0
#: Least mesh beyond the outer wheels of a vehicle with several wheels (m): at least 20 m,
#: and more where convergence demands it: a half car on a rough n = 8 transition gives
#: peak-force differences against a 60 m margin of 0.89 % at 20 m, 0.51 % at 25 m, 0.28 % at
#: 30 m and 0.14 % at 40 m (of the peak; waves reflected at the clamped ends, not the static
#: decay). 0.5 % needs 30 m, the automatic margin (test_model_multiwheel).
MIN_MARGIN = 30.0
#: Smallest beta times the margin: the static deflection e^(-beta r) has fallen below 1e-6 of
#: its peak at the clamped ends (e^-14 = 8e-7); for one wheel the margin is L/2.
MIN_DECAY = 14.0
#: Relative tolerance of "on a node" (offsets are multiples of the element length up to round-off).
NODE_TOLERANCE = 1e-6


def has_car_layout(cfg: Mapping[str, Any]) -> bool:
    """True for the four wheels of the half car (``half_car``, or moving forces laid out as a car)."""
    return cfg['vehicle.model'] == 'half_car' or (
        cfg['vehicle.model'] == 'moving_force' and cfg['vehicle.axle_layout'] == 'car')


def car_span(cfg: Mapping[str, Any]) -> float:
    """Distance from the leading to the last wheel of one car, 2 l_c + 2 l_w (m)."""
    return cfg['car.bogie_spacing'] + cfg['car.wheelbase']


def wheel_offsets(cfg: Mapping[str, Any]) -> np.ndarray:
    """``r_i`` (m, <= 0) of every wheel, leading first."""
    if not has_car_layout(cfg):
        return np.zeros(1)
    car = np.array([0.0, -cfg['car.wheelbase'], -cfg['car.bogie_spacing'], -car_span(cfg)])
    back = cfg['train.car_spacing'] * np.arange(cfg['train.cars'])
    return (car[None, :] - back[:, None]).ravel()


def vehicle_span(cfg: Mapping[str, Any]) -> float:
    """Distance from the leading to the last wheel (m)."""
    return float(-wheel_offsets(cfg)[-1])


def check_vehicle(cfg: Mapping[str, Any]) -> None:
    """Refuse a wheel layout that is not a vehicle (message: the key, the value, the bound)."""
    if cfg['train.cars'] > 1 and not has_car_layout(cfg):
        raise ConfigError(f"train.cars={cfg['train.cars']} needs cars with four wheels: set "
                          f"vehicle.model=half_car or vehicle.axle_layout=car (vehicle.model="
                          f"{cfg['vehicle.model']} has one wheel)")
    if not has_car_layout(cfg):
        return
    if cfg['car.wheelbase'] >= cfg['car.bogie_spacing']:
        raise ConfigError(f"car.wheelbase={cfg['car.wheelbase']!r} m is out of range: the wheels "
                          f"of the two bogies would overlap; allowed car.wheelbase < "
                          f"car.bogie_spacing={cfg['car.bogie_spacing']:g} m")
    if cfg['train.cars'] > 1 and cfg['train.car_spacing'] <= car_span(cfg):
        raise ConfigError(f"train.car_spacing={cfg['train.car_spacing']!r} m is out of range: "
                          f"shorter than the car's wheel span car.bogie_spacing + car.wheelbase = "
                          f"{car_span(cfg):g} m; allowed train.car_spacing > {car_span(cfg):g} m")


def decay_rate(cfg: Mapping[str, Any]) -> float:
    """beta = (k / 4EI)^(1/4) (1/m) of the softest track part (transition or segments)."""
    ratios = [1.0, cfg['transition.stiffness_ratio']]
    ratios += [seg['stiffness_ratio'] if isinstance(seg, Mapping) else seg[1]
               for seg in cfg.get('track.segments') or ()]
    k = cfg['foundation.stiffness'] * min(ratios)
    return (k / (4.0 * cfg['rail.flexural_rigidity'])) ** 0.25


def required_margin(cfg: Mapping[str, Any]) -> float:
    """Least mesh ahead of the leading and behind the last wheel (m): the rail's decay
    ``beta L_m >= 14`` and, for several wheels, :data:`MIN_MARGIN`."""
    decay = MIN_DECAY / decay_rate(cfg)
    return decay if len(wheel_offsets(cfg)) == 1 else max(MIN_MARGIN, decay)


def resolved(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of ``cfg`` with the automatic mesh sized (:func:`resolve_mesh`). A validated
    configuration keeps ``mesh.length = 0`` / ``mesh.elements = 0``, so that the mesh follows
    the vehicle when a configuration is validated again with another vehicle; the model and
    the checks work on this copy."""
    return resolve_mesh(dict(cfg))


def resolve_mesh(cfg: dict[str, Any]) -> dict[str, Any]:
    """``cfg`` with ``mesh.length = 0`` / ``mesh.elements = 0`` replaced in place by the
    automatic values (see the module docstring); other values unchanged."""
    if cfg['mesh.length'] == 0.0 and cfg['mesh.elements'] == 0:
        # whole elements of ELEMENT_LENGTH, so that a wheel between nodes is named as such
        elements = math.ceil(round((vehicle_span(cfg) + 2.0 * MARGIN) / ELEMENT_LENGTH, 6))
        cfg['mesh.length'], cfg['mesh.elements'] = elements * ELEMENT_LENGTH, elements
    if cfg['mesh.length'] == 0.0:
        cfg['mesh.length'] = vehicle_span(cfg) + 2.0 * MARGIN
    if cfg['mesh.elements'] == 0:
        elements = max(4, int(round(cfg['mesh.length'] / ELEMENT_LENGTH)))
        span = int(round(vehicle_span(cfg) / ELEMENT_LENGTH))
        elements += (elements - span) % 2        # wheels centred (one wheel: the middle node)
        cfg['mesh.elements'] = elements
    return cfg


def _nearest(value: float, step: float) -> str:
    lo = math.floor(value / step) * step
    return f'{lo:.6g} or {lo + step:.6g}' if lo > 0 else f'{lo + step:.6g}'


def _on_nodes(cfg: Mapping[str, Any], length: float) -> None:
    keys = ['car.wheelbase', 'car.bogie_spacing'] if has_car_layout(cfg) else []
    keys += ['train.car_spacing'] if cfg['train.cars'] > 1 else []
    for key in keys:
        ratio = cfg[key] / length
        if abs(ratio - round(ratio)) > NODE_TOLERANCE * max(1.0, ratio):
            raise ConfigError(f'{key}={cfg[key]!r} m puts a wheel between mesh nodes: every wheel '
                              f'must sit on a node of the {length:.6g} m elements (mesh.length/'
                              f'mesh.elements); nearest valid {key} = {_nearest(cfg[key], length)} m')


def mesh_nodes(cfg: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Node coordinates ``r`` (m, rear end first) of a resolved mesh and the node index of
    every wheel (leading first). The wheels are centred to the nearest node; for one wheel
    and an even element count, the wheel is at the middle node and ``r = -L/2 .. L/2``."""
    length, elements = cfg['mesh.length'], cfg['mesh.elements']
    element = length / elements
    offsets, span = wheel_offsets(cfg), vehicle_span(cfg)
    parity = (elements - int(round(span / element))) % 2
    rear = -0.5 * length - 0.5 * span - 0.5 * element * parity
    nodes = rear + element * np.arange(elements + 1)
    index = np.rint((offsets - rear) / element).astype(np.int64)
    return nodes, index


def check_layout(cfg: Mapping[str, Any]) -> None:
    """The vehicle's wheel layout (:func:`check_vehicle`) and the mesh it needs (:func:`check_mesh`)."""
    check_vehicle(cfg)
    check_mesh(cfg)


def check_mesh(cfg: Mapping[str, Any]) -> None:
    """Refuse a resolved mesh the wheels do not fit on: wheels between nodes, margins too
    short (naming the length it would need)."""
    length, elements = cfg['mesh.length'], cfg['mesh.elements']
    if elements < 4:
        raise ConfigError(f'mesh.elements={elements!r} is out of range: allowed 0 (automatic) '
                          f'or [4, 100000]')
    element = length / elements
    _on_nodes(cfg, element)
    nodes, index = mesh_nodes(cfg)
    front, back = nodes[-1], wheel_offsets(cfg)[-1] - nodes[0]
    need = required_margin(cfg)
    if min(front, back) < need * (1.0 - 1e-9):
        span, span_elements = vehicle_span(cfg), int(round(vehicle_span(cfg) / element))
        fit = math.ceil((span + 2.0 * need) / element * (1.0 - 1e-12))
        fit += (fit - span_elements) % 2                    # centred on a node
        raise ConfigError(
            f'mesh.length={length!r} m is too short for the vehicle: its wheels span {span:g} m '
            f'and the mesh must reach {need:.4g} m ahead of the leading and behind the last '
            f'wheel (here {front:.4g} m and {back:.4g} m): allowed mesh.length >= '
            f'{fit * element:.6g} m, or mesh.length=0 (automatic, '
            f'{span + 2.0 * MARGIN:g} m)')
