"""Standard ROS message types of the simulation, for tools that know no rail_mem_sim_msgs.

- ``geometry_msgs/WrenchStamped`` per wheel: the contact force on the wheel as ``force.z``.
- ``visualization_msgs/MarkerArray``: the deformed rail (a line strip, deflection exaggerated),
  the wheels, the foundation's stiffness segments and, on a sleeper track, the sleepers (one
  cube list, each cube at its seat, its displacement exaggerated as the rail's), for RViz and
  Foxglove 3D panels.
- ``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics``, as ``diagnostic_updater`` would
  publish it (that package is not among the PyPI wheels): one status of the simulation.

Frame ``rail``: the moving frame of the method, x along the track from the leading wheel's
contact point (m, in the direction of travel), z up. Builders only: the node publishes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from builtin_interfaces.msg import Duration as DurationMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, WrenchStamped
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from rail_mem_sim.model.track.foundation import FoundationProfile

FRAME = 'rail'
#: Rail deflections (mm) are drawn this many times larger, to be seen beside a 1 m wheel.
DEFLECTION_SCALE = 200.0
WHEEL_DIAMETER_M = 0.92
#: A sleeper as drawn (m): along the track, across it, its depth; its top just under the rail.
SLEEPER_SIZE = (0.25, 2.6, 0.2)
#: Markers outlive two publishing periods (10 Hz), so a stopped node's markers vanish.
MARKER_LIFETIME_S = 0.5


def wrenches(header_stamp, forces: Sequence[float]) -> list[WrenchStamped]:
    """One WrenchStamped per wheel: ``force.z`` = contact force on the wheel (N, up +, which is
    the compressive wheel-rail force of the custom topics)."""
    out = []
    for force in forces:
        msg = WrenchStamped()
        msg.header.stamp, msg.header.frame_id = header_stamp, FRAME
        msg.wrench.force.z = float(force)
        out.append(msg)
    return out


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _marker(stamp, ns: str, marker_id: int, kind: int) -> Marker:
    m = Marker()
    m.header.stamp, m.header.frame_id = stamp, FRAME
    m.ns, m.id, m.type, m.action = ns, marker_id, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    seconds = int(MARKER_LIFETIME_S)
    m.lifetime = DurationMsg(sec=seconds, nanosec=int((MARKER_LIFETIME_S - seconds) * 1e9))
    return m


@dataclass
class Scene:
    """What the markers show, in the moving frame."""

    r: np.ndarray                  # node coordinates (m)
    deflection: np.ndarray         # rail deflection at the nodes (m, down +)
    wheel_offsets: Sequence[float]
    wheel_deflections: Sequence[float]   # rail deflection under each wheel (m, down +)
    change_points: Sequence[float]  # stiffness change points, relative to the contact (m)
    stiffness: Sequence[float]     # per segment (N/m^2), one more than change points
    seat_r: np.ndarray = field(default_factory=lambda: np.zeros(0))   # rail seats (m); none: continuous
    sleeper_displacement: np.ndarray = field(default_factory=lambda: np.zeros(0))  # at each seat (m, down +)


class MarkerPoints:
    """The Point messages of the rail's line strip and the sleepers' cubes, kept and moved from
    one marker message to the next: a Point made anew costs 1.2 us, its two coordinates set
    0.4 us (rclpy checks every keyword and field in Python), and the rail has a point per node
    (601 for one wheel). A message built with them changes when the next one is built: send
    it first. The nodes and seats keep their places in the moving frame from one message to the
    next: only their heights are set again then."""

    def __init__(self) -> None:
        self.pools: dict[str, list[Point]] = {'rail': [], 'sleepers': []}
        self._x: dict[str, np.ndarray] = {}

    def placed(self, which: str, x: np.ndarray, z: np.ndarray) -> list[Point]:
        """The points of ``which`` at ``(x, 0, z)``."""
        pool = self.pools[which]
        if len(pool) != len(x):
            pool[:] = [Point() for _ in range(len(x))]
            self._x.pop(which, None)
        if not np.array_equal(self._x.get(which, ()), x):
            for point, px in zip(pool, x.tolist()):
                point.x = px
            self._x[which] = np.array(x, dtype=float)
        for point, pz in zip(pool, z.tolist()):
            point.z = pz
        return pool


def markers(stamp, scene: Scene, points: MarkerPoints | None = None) -> MarkerArray:
    """Rail line strip, wheel spheres, stiffness segment boxes and the sleepers; their points
    from ``points`` (a new set when None)."""
    points = points or MarkerPoints()
    rail = _marker(stamp, 'rail', 0, Marker.LINE_STRIP)
    rail.scale.x = 0.05
    rail.color = _color(0.85, 0.85, 0.9)
    rail.points = points.placed('rail', np.asarray(scene.r, dtype=float),
                                -np.asarray(scene.deflection, dtype=float) * DEFLECTION_SCALE)
    out = [rail]
    for i, (offset, w) in enumerate(zip(scene.wheel_offsets, scene.wheel_deflections)):
        wheel = _marker(stamp, 'wheels', i, Marker.CYLINDER)
        wheel.pose.position.x = float(offset)
        wheel.pose.position.z = WHEEL_DIAMETER_M / 2 - float(w) * DEFLECTION_SCALE
        # The cylinder's axis is its z: turn it onto y, the axle.
        wheel.pose.orientation.x = wheel.pose.orientation.w = math.sqrt(0.5)
        wheel.scale.x = wheel.scale.y = WHEEL_DIAMETER_M
        wheel.scale.z = 0.15
        wheel.color = _color(0.9, 0.5, 0.1)
        out.append(wheel)
    out.extend(_segments(stamp, scene))
    if len(scene.seat_r):
        out.append(_sleepers(stamp, scene, points))
    return MarkerArray(markers=out)


def _sleepers(stamp, scene: Scene, points: MarkerPoints) -> Marker:
    """One cube per rail seat, under the rail, moved down by its sleeper's displacement."""
    cubes = _marker(stamp, 'sleepers', 0, Marker.CUBE_LIST)
    cubes.scale.x, cubes.scale.y, cubes.scale.z = SLEEPER_SIZE
    cubes.color = _color(0.55, 0.5, 0.45)
    centre = -0.5 * SLEEPER_SIZE[2] - 0.03
    cubes.points = points.placed('sleepers', np.asarray(scene.seat_r, dtype=float),
                                 centre - np.asarray(scene.sleeper_displacement, dtype=float) * DEFLECTION_SCALE)
    return cubes


def _segments(stamp, scene: Scene) -> list[Marker]:
    """A box under the rail per stiffness segment within the mesh: blue soft, red stiff."""
    lo, hi = float(scene.r[0]), float(scene.r[-1])
    edges = [lo, *[min(max(p, lo), hi) for p in scene.change_points], hi]
    k = np.asarray(scene.stiffness, dtype=float)
    k_lo, k_hi = float(k.min()), float(k.max())
    out = []
    for j, (start, end) in enumerate(zip(edges, edges[1:])):
        box = _marker(stamp, 'stiffness', j, Marker.CUBE)
        length = end - start
        box.action = Marker.ADD if length > 0 else Marker.DELETE
        box.pose.position.x, box.pose.position.z = (start + end) / 2, -0.35
        box.scale.x, box.scale.y, box.scale.z = max(length, 1e-3), 1.2, 0.4
        stiff = (k[j] - k_lo) / (k_hi - k_lo) if k_hi > k_lo else 0.0
        box.color = _color(0.2 + 0.7 * stiff, 0.3, 0.9 - 0.7 * stiff, 0.6)
        out.append(box)
    return out


def scene_of(model) -> Scene:
    """The scene of a TrackVehicleModel now (its multi-wheel attributes where it has them)."""
    r, deflection = model.rail_profile()
    offsets = np.asarray(getattr(model, 'wheel_offsets', (0.0,)), dtype=float)
    profile = getattr(model, 'profile', None) or FoundationProfile.from_config(model.config, model.stiffness_ratio)
    seats = model.seat_state()
    return Scene(r=r, deflection=deflection, wheel_offsets=offsets,
                 wheel_deflections=np.interp(offsets, r, deflection),
                 change_points=np.asarray(profile.points, dtype=float) - model.position,
                 stiffness=profile.stiffness, seat_r=seats['r'], sleeper_displacement=seats['sleeper'])


@dataclass
class Health:
    """What the diagnostics status reports."""

    name: str
    state: str
    achieved_rtf: float
    requested_rtf: float
    behind: bool
    paused: bool
    finished: bool
    last_error: str
    sim_time: float
    distance: float
    step_count: int
    #: Ride comfort key-value pairs (:class:`~.ride_monitor.RideMonitor`) and the actuator
    #: commands' counts (:class:`~.actuation.Actuation`), appended as they are.
    comfort: dict = field(default_factory=dict)


def diagnostics(stamp, health: Health) -> DiagnosticArray:
    """One DiagnosticStatus: ERROR after a numerical failure, WARN when behind the requested
    real-time factor, otherwise OK; the values as diagnostic_updater's key-value pairs."""
    if health.last_error:
        level, message = DiagnosticStatus.ERROR, f'diverged: {health.last_error}'
    elif health.behind:
        level, message = DiagnosticStatus.WARN, (
            f'falling behind: real-time factor {health.achieved_rtf:.3g} of {health.requested_rtf:g}')
    else:
        level, message = DiagnosticStatus.OK, health.state.lower()
    values = {
        'state': health.state,
        'real_time_factor': f'{health.achieved_rtf:.6g}',
        'requested_real_time_factor': f'{health.requested_rtf:g}',
        'behind': str(health.behind), 'paused': str(health.paused),
        'finished': str(health.finished), 'diverged': str(bool(health.last_error)),
        'last_error': health.last_error, 'sim_time_s': f'{health.sim_time:.6f}',
        'distance_m': f'{health.distance:.3f}', 'step_count': str(health.step_count),
        **health.comfort,
    }
    status = DiagnosticStatus(level=level, name=health.name, message=message,
                              hardware_id='rail_mem_sim',
                              values=[KeyValue(key=k, value=v) for k, v in values.items()])
    array = DiagnosticArray(status=[status])
    array.header.stamp = stamp
    return array
