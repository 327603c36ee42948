"""The coupled train-track Newmark step: :class:`TrackVehicleModel`.

Each step: kinematics (speed ramp), transition location, ``rhs = M p + C q``, one banded
solve for the rail response without contact force ``u_free`` (the response per newton of
contact force ``g`` is reused while the matrix is unchanged; with the transition inside the
mesh at constant speed both come from :class:`~.twisted.TwistedSolver` without refactoring
the changed matrix), the vehicle's free response,
the exact scalar contact solve on ``delta = delta_free - compliance * F``, and the update
``u = u_free + F g``. Sign convention: see :mod:`rail_mem_sim.model.contact`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from . import banded
from .beam import MovingElementRail
from .contact import hertz_constant, hertz_indentation, linear_constant, solve_hertz, solve_linear
from .foundation import FoundationProperties, TransitionLocation, locate
from .irregularity import height_at
from .jumps import EpisodeTracker
from .newmark import NewmarkConstants
from .twisted import TwistedSolver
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
    def empty(cls, n: int) -> "StepBatch":
        return cls(**{f.name: (np.zeros(n, dtype=bool) if f.name == "in_contact" else np.zeros(n))
                      for f in fields(cls)})

    def head(self, n: int) -> "StepBatch":
        return StepBatch(**{f.name: getattr(self, f.name)[:n] for f in fields(self)})

    @classmethod
    def concatenate(cls, batches: list["StepBatch"]) -> "StepBatch":
        return cls(**{f.name: np.concatenate([getattr(b, f.name) for b in batches])
                      for f in fields(cls)})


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
        self.time = self.position = self.acceleration = 0.0
        self.speed = self.target_speed = cfg["vehicle.speed"]
        self.stiffness_ratio = cfg["transition.stiffness_ratio"]
        self.irregularity_amplitude = cfg["irregularity.amplitude"]
        self.episodes = EpisodeTracker()
        self.steps = 0
        self._configure()
        self._static_start()

    def _configure(self) -> None:
        """(Re)build all matrices for the current speed, acceleration and foundation."""
        self.props = FoundationProperties.from_config(self.config, self.stiffness_ratio)
        self.rail.configure(self.speed, self.acceleration, self.props, self._location(self.position))
        # at constant speed the factors of the k1 and k2 matrices serve every phase
        self._twisted = (TwistedSolver.build(self.rail)
                         if not self.props.uniform and self.acceleration == 0.0 else None)
        if self._twisted is not None:
            self._rhs = self._twisted.rhs
        else:
            self._rhs = np.zeros(self.rail.n_dof)
            self._factor()

    def _factor(self) -> None:
        """Factor the assembled effective matrix and the response to a unit contact force."""
        ab = self.rail.keff_band
        self._lu = banded.BandLU.factor(ab) or banded.PivotedBandSolver(ab)
        unit = np.zeros(self.rail.n_dof)
        unit[self.rail.contact_dof] = 1.0
        self._unit_response = self._lu.solve(unit)

    def _solve(self) -> tuple[np.ndarray, np.ndarray]:
        """Solve the step's system in place in :attr:`_rhs`: ``(u_free, g)``."""
        if self._twisted is not None:
            loc = self.rail.location
            split = self.rail.eff_blocks[loc.element] if loc.phase == 2 else None
            return self._twisted.solve(loc, split)
        return self._lu.solve_in_place(self._rhs), self._unit_response

    def _location(self, position: float) -> TransitionLocation:
        if self.props.uniform:
            return TransitionLocation(1)
        r = self.rail
        return locate(self.config["transition.position"] - position, r.nodes[0],
                      r.element_length, r.elements)

    def _static_start(self) -> None:
        rail = self.rail
        load = np.zeros(rail.n_dof)
        load[rail.contact_dof] = self.static_load
        self.u = banded.PivotedBandSolver(rail.static_stiffness_band()).solve(load)
        p, q = rail.history_buffer
        p[:], q[:] = self.newmark.history(self.u, 0.0, 0.0)
        deflection = self.u[rail.contact_dof]
        delta = (self.static_load / self.contact_stiffness if self.linear
                 else hertz_indentation(self.static_load, self.hertz))
        self.vehicle.set_static(deflection + delta - self._irregularity(0.0))
        self.contact_force, self.indentation = self.static_load, delta
        self._scratch = np.zeros(rail.n_dof)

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
        self.target_speed = float(speed)

    def set_stiffness_ratio(self, ratio: float) -> None:
        """Change k2/k1 beyond the transition now (rebuilds the matrices)."""
        cfg = dict(self.config, **{"transition.stiffness_ratio": ratio,
                                   "vehicle.speed": max(self.speed, self.target_speed)})
        self.stiffness_ratio = validate(cfg)["transition.stiffness_ratio"]
        self._configure()

    def set_irregularity_amplitude(self, amplitude: float) -> None:
        """Change the irregularity amplitude a (m) from the next step on."""
        cfg = dict(self.config, **{"irregularity.amplitude": amplitude})
        self.irregularity_amplitude = validate(cfg)["irregularity.amplitude"]

    # -- read-out -------------------------------------------------------------------------
    @property
    def finished(self) -> bool:
        """True once the contact point has travelled ``solver.distance``."""
        return self.position >= self.config["solver.distance"] - 1e-9

    @property
    def transition_phase(self) -> int:
        """1: transition ahead of the mesh (or none), 2: inside it, 3: behind it."""
        return self.rail.location.phase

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
    def _kinematics(self, dt: float, a_max: float) -> tuple[float, float]:
        """Acceleration over the coming step and the new speed (exact ramp end)."""
        dv = self.target_speed - self.speed
        if dv == 0.0:
            return 0.0, self.speed
        step = max(-a_max * dt, min(a_max * dt, dv))
        return step / dt, self.speed + step

    def advance(self, n_steps: int) -> StepBatch:
        """Advance up to ``n_steps`` time steps (fewer if ``solver.distance`` is reached)."""
        cfg = self.config
        dt, a_max, distance = self.newmark.dt, cfg["vehicle.max_acceleration"], cfg["solver.distance"]
        out = StepBatch.empty(n_steps)
        rail, veh = self.rail, self.vehicle
        c, h_w = rail.contact_dof, veh.response[2]
        p, q = rail.history_buffer
        scratch = self._scratch
        lam, xc = cfg["irregularity.wavelength"], cfg["irregularity.ramp_length"]
        done = 0
        while done < n_steps and self.position < distance - 1e-9:
            accel, speed = self._kinematics(dt, a_max)
            position = self.position + self.speed * dt + 0.5 * accel * dt * dt
            if accel != self.acceleration or speed != self.speed:
                self.speed, self.acceleration = speed, accel
                self._configure()
            if not self.props.uniform:
                loc = self._location(position)
                if loc != rail.location:
                    rail.move_transition(loc, update_band=self._twisted is None)
                    if self._twisted is None:
                        self._factor()
            rail.history_force(self._rhs)
            u_free, g = self._solve()
            irr = height_at(position, self.irregularity_amplitude, lam, xc)
            if self.moving_force:
                force, delta = self.static_load, math.nan
            else:
                z, wheel_free = veh.predict()
                delta_free = wheel_free - u_free[c] + irr
                compliance = g[c] - h_w
                if self.linear:
                    force, delta = solve_linear(delta_free, compliance, self.contact_stiffness)
                else:
                    force, delta = solve_hertz(delta_free, compliance, self.hertz)
                veh.commit(z, force)
                wheel = wheel_free + force * h_w
            np.multiply(g, force, out=scratch)
            u_free += scratch
            self.u = u_free     # the next step's right-hand side overwrites it in place
            self.newmark.update_history(self.u, p, q)
            self.position, self.time = position, self.time + dt
            self.contact_force, self.indentation = force, delta
            out.time[done], out.position[done], out.speed[done] = self.time, position, self.speed
            out.contact_force[done], out.indentation[done], out.irregularity[done] = force, delta, irr
            out.in_contact[done] = delta > 0.0 if not self.moving_force else True
            out.rail_deflection_contact[done] = self.u[c]
            out.wheelset_displacement[done] = math.nan if self.moving_force else wheel
            done += 1
        self.steps += done
        batch = out.head(done)
        self.episodes.update(batch.position, batch.in_contact, batch.time)
        return batch
