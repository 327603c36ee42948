"""The coupled train-track Newmark step: :class:`TrackVehicleModel`.

Set-up (matrices, static start, run-time changes) is here; every time step runs in the
compiled kernel (:mod:`.kernel`, design and sign conventions there): kinematics of the speed
ramp, the foundation under the moving mesh, the band solve, the vehicle and the exact scalar
contact solve. Sign convention: see :mod:`rail_mem_sim.model.contact`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from . import kernel
from .beam import MovingElementRail
from .contact import hertz_constant, hertz_indentation, linear_constant
from .foundation import FoundationProfile
from .irregularity import height_at
from .jumps import EpisodeTracker
from .newmark import NewmarkConstants
from .params import ConfigError, critical_speed, validate
from .vehicle import SprungVehicle


@dataclass
class StepBatch:
    """Per-step records of :meth:`TrackVehicleModel.advance` (SI units, one entry per step).

    ``position`` is the contact position s (m from the start of travel); displacements are
    positive down, ``irregularity`` positive up, ``indentation`` positive in compression.
    For ``vehicle.model = moving_force`` the indentation and wheelset displacement are NaN.
    With the linear contact law ``in_contact`` is False where the force is tensile.
    """

    time: np.ndarray
    position: np.ndarray
    speed: np.ndarray
    contact_force: np.ndarray
    indentation: np.ndarray
    irregularity: np.ndarray
    in_contact: np.ndarray
    rail_deflection_contact: np.ndarray
    wheelset_displacement: np.ndarray

    def __len__(self) -> int:
        return len(self.time)

    @classmethod
    def from_records(cls, out: np.ndarray) -> "StepBatch":
        """From the kernel's ``(9, steps)`` records, rows in field order."""
        return cls(**{f.name: (out[k] != 0.0 if f.name == "in_contact" else out[k].copy())
                      for k, f in enumerate(fields(cls))})


class TrackVehicleModel:
    """Vehicle on a rail on a (possibly stepped) Winkler foundation, moving-element method.

    Parameters
    ----------
    config : dict
        Flat dotted-key configuration (see :mod:`rail_mem_sim.model.params`); validated here.
    """

    def __init__(self, config: dict):
        self.config = validate(dict(config))
        self.reset()

    # -- set-up ---------------------------------------------------------------------------
    def reset(self) -> None:
        """Steady-state start at the current parameters: moving-frame static deflection
        under W at the initial speed, vehicle in static equilibrium, at travel s = 0."""
        cfg = self.config
        self.newmark = NewmarkConstants(cfg["solver.dt"])
        self.rail = MovingElementRail(cfg, self.newmark)
        self.vehicle = SprungVehicle(cfg, self.newmark)
        self.moving_force = cfg["vehicle.model"] == "moving_force"
        self.static_load = self.vehicle.static_load
        self.hertz = hertz_constant(cfg["contact.young_modulus"], cfg["contact.poisson_ratio"],
                                    cfg["contact.wheel_radius"], cfg["contact.rail_radius"])
        self.linear = cfg["contact.model"] == "linear"
        self.contact_stiffness = linear_constant(self.hertz, self.static_load)
        self.stiffness_ratio = cfg["transition.stiffness_ratio"]
        self._par = self._parameters()
        self._state = np.zeros(kernel.N_STATE)
        self._state[[kernel.T_SPEED, kernel.T_TARGET]] = cfg["vehicle.speed"]
        self._state[kernel.T_AMPLITUDE] = cfg["irregularity.amplitude"]
        self.episodes = EpisodeTracker()
        self.steps = 0
        self._configure()
        self._static_start()

    def _parameters(self) -> np.ndarray:
        cfg, nm, rail = self.config, self.newmark, self.rail
        law = (kernel.LAW_MOVING_FORCE if self.moving_force
               else kernel.LAW_LINEAR if self.linear else kernel.LAW_HERTZ)
        values = {kernel.P_DT: nm.dt, kernel.P_CV: nm.c_v, kernel.P_MASS_SCALE: nm.mass_scale,
                  kernel.P_DAMPING_SCALE: nm.damping_scale, kernel.P_REAR: rail.nodes[0],
                  kernel.P_LENGTH: rail.element_length,
                  kernel.P_MAX_ACCEL: cfg["vehicle.max_acceleration"],
                  kernel.P_DISTANCE: cfg["solver.distance"] or math.inf,   # 0: endless
                  kernel.P_WAVELENGTH: cfg["irregularity.wavelength"],
                  kernel.P_RAMP: cfg["irregularity.ramp_length"], kernel.P_HERTZ: self.hertz,
                  kernel.P_LINEAR: self.contact_stiffness, kernel.P_STATIC_LOAD: self.static_load,
                  kernel.P_LAW: law}
        par = np.zeros(kernel.N_PAR)
        par[list(values)] = list(values.values())
        return par

    def _configure(self) -> None:
        """(Re)build all matrices for the current speed, acceleration and foundation."""
        profile = FoundationProfile.from_config(self.config, self.stiffness_ratio)
        self.rail.configure(profile, self.position, self.speed, self.acceleration)

    def _static_start(self) -> None:
        rail, veh = self.rail, self.vehicle
        u = rail.static_deflection(self.speed, self.static_load)
        rail.state.u[:] = u
        p, q = rail.history_buffer
        p[:], q[:] = self.newmark.history(u, 0.0, 0.0)
        delta = (self.static_load / self.contact_stiffness if self.linear
                 else hertz_indentation(self.static_load, self.hertz))
        veh.set_static(u[rail.contact_dof] + delta - self._irregularity(0.0))
        self._state[kernel.T_FORCE], self._state[kernel.T_DELTA] = self.static_load, delta
        self._vehicle = veh.kernel_state()

    def _irregularity(self, x: float) -> float:
        cfg = self.config
        return height_at(x, self.irregularity_amplitude, cfg["irregularity.wavelength"],
                         cfg["irregularity.ramp_length"])

    # -- run-time changes -----------------------------------------------------------------
    def _speed_limit(self, ratio: float) -> float:
        cfg = self.config
        k = cfg["foundation.stiffness"] * min(1.0, ratio)
        return critical_speed(k, cfg["rail.flexural_rigidity"], cfg["rail.mass_per_length"])

    def set_target_speed(self, speed: float) -> None:
        """Ramp to ``speed`` (m/s) at ``vehicle.max_acceleration``; must be in (0, v_cr)."""
        v_cr = self._speed_limit(self.stiffness_ratio)
        if not (math.isfinite(speed) and 0.0 < speed < v_cr):
            raise ConfigError(f"vehicle.speed={speed!r} is out of range: allowed (0, {v_cr:.6g}) m/s")
        self._state[kernel.T_TARGET] = float(speed)

    def set_stiffness_ratio(self, ratio: float) -> None:
        """Change k2/k1 beyond the transition now (rebuilds the matrices)."""
        cfg = dict(self.config, **{"transition.stiffness_ratio": ratio,
                                   "vehicle.speed": max(self.speed, self.target_speed)})
        self.stiffness_ratio = validate(cfg)["transition.stiffness_ratio"]
        self._configure()

    def set_irregularity_amplitude(self, amplitude: float) -> None:
        """Change the irregularity amplitude a (m) from the next step on."""
        cfg = dict(self.config, **{"irregularity.amplitude": amplitude})
        self._state[kernel.T_AMPLITUDE] = validate(cfg)["irregularity.amplitude"]

    # -- read-out -------------------------------------------------------------------------
    time = property(lambda self: float(self._state[kernel.T_TIME]), doc="Time (s).")
    position = property(lambda self: float(self._state[kernel.T_POSITION]),
                        doc="Contact position s (m from the start of travel).")
    speed = property(lambda self: float(self._state[kernel.T_SPEED]), doc="Speed (m/s).")
    acceleration = property(lambda self: float(self._state[kernel.T_ACCEL]),
                            doc="Acceleration over the last step (m/s^2).")
    target_speed = property(lambda self: float(self._state[kernel.T_TARGET]),
                            doc="Speed the ramp heads for (m/s).")
    irregularity_amplitude = property(lambda self: float(self._state[kernel.T_AMPLITUDE]),
                                      doc="Irregularity amplitude a (m).")
    contact_force = property(lambda self: float(self._state[kernel.T_FORCE]),
                             doc="Contact force of the last step (N, >= 0 for Hertz).")
    indentation = property(lambda self: float(self._state[kernel.T_DELTA]),
                           doc="Indentation of the last step (m, compression +).")

    @property
    def u(self) -> np.ndarray:
        """Rail displacement DOFs (m, down +; rotations times the element length)."""
        return self.rail.state.u

    @property
    def finished(self) -> bool:
        """True once the contact point has travelled ``solver.distance`` (never if it is 0)."""
        distance = self.config["solver.distance"]
        return distance > 0.0 and self.position >= distance - 1e-9

    @property
    def transition_phase(self) -> int:
        """1: transition ahead of the mesh (or none), 2: inside it, 3: behind it."""
        return self.rail.phase()

    @property
    def in_contact(self) -> bool:
        """Whether the wheel touched the rail at the last step (always, for a moving force)."""
        return self.moving_force or self.indentation > 0.0

    @property
    def contact_deflection(self) -> float:
        """Rail deflection at the contact point r = 0 (m, down +)."""
        return float(self.u[self.rail.contact_dof])

    @property
    def episode_count(self) -> int:
        """Loss-of-contact episodes since the start (the one in progress included)."""
        return self.episodes.count

    def rail_profile(self) -> tuple[np.ndarray, np.ndarray]:
        """Moving coordinates r (m) of the nodes and the rail deflection there (m, down +)."""
        return self.rail.nodes.copy(), self.u[0::2].copy()

    def vehicle_state(self) -> dict:
        """Car body, bogie and wheelset displacement/velocity/acceleration (down +, SI)."""
        return self.vehicle.state()

    # -- stepping -------------------------------------------------------------------------
    def advance(self, n_steps: int) -> StepBatch:
        """Advance up to ``n_steps`` time steps (fewer if ``solver.distance`` is reached)."""
        out = np.empty((kernel.OUT_ROWS, n_steps))
        done, bad = kernel.advance(self.rail.state, self._vehicle, self._par, self._state,
                                   out, n_steps)
        self.steps += done
        batch = StepBatch.from_records(out[:, :done])
        self.episodes.update(batch.position, batch.in_contact, batch.time)
        if bad >= 0:
            raise np.linalg.LinAlgError(f"zero pivot in column {bad} of the effective matrix "
                                        f"at t = {self.time:.6g} s")
        return batch
