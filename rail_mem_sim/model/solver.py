"""The coupled train-track Newmark step: :class:`TrackVehicleModel`.

Set-up (matrices, static start, run-time changes) is here; every time step runs in the
compiled kernel (:mod:`.kernel`, design and
sign conventions there): kinematics of the speed ramp, the foundation under the moving mesh,
the band solve, the vehicle and the exact contact solve of all wheels together. One wheel or
several (:mod:`.layout`: leading wheel at r = 0, the others at r_i < 0, each at x_i = s + r_i).
Sign convention: see :mod:`rail_mem_sim.model.contact`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

import numpy as np

from . import defects, kernel, refine
from .beam import MovingElementRail
from .contact import MAX_SWEEPS, hertz_constant, hertz_indentation, linear_constant
from .foundation import profile_from_config
from .irregularity import railhead, railhead_from_config
from .jumps import WheelEpisodes
from .layout import wheel_offsets
from .newmark import NewmarkConstants
from .checks import critical_speed, softest_stiffness
from .config import Config, validate
from .errors import ConfigError
from . import sleepers as sl
from .seats import SleeperTrack
from .sleepers import move_window, seat_constants, seat_positions, seat_slots, seat_state, static_start
from .vehicle import build_vehicle

#: What a time step of its own needs (:meth:`TrackVehicleModel._stepper`): the Newmark
#: constants, the rail, the vehicle and its kernel view, the kernel parameters, the seats.
_STEPPER = ('newmark', 'rail', 'vehicle', '_vehicle', '_par', 'seats')
#: The records one call of the compiled refined stepping has room for, in bytes (it takes as
#: many steps of solver.dt as fit, and stops before one that might not), and the room it keeps
#: beyond one record per step of solver.dt for the windows' medium and fine steps.
CHUNK_BYTES, WINDOW_RECORDS = 64 * 2**20, 4096


@dataclass
class StepBatch:
    """Per-step records of :meth:`TrackVehicleModel.advance` (SI units, one entry per step).

    ``position`` is the contact position s (m from the start of travel); displacements are
    positive down, ``irregularity`` positive up, ``indentation`` positive in compression.
    For ``vehicle.model = moving_force`` the indentation and wheelset displacement are NaN.
    With the linear contact law ``in_contact`` is False where the force is tensile.

    The one-wheel fields are the leading wheel's. The ``wheel_*`` fields hold every wheel,
    shape ``(steps, wheels)``, leading wheel first (column 0 equals the one-wheel field);
    ``wheel_irregularity`` is the railhead under each wheel at its own ``x_i = s + r_i``.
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
    wheel_contact_force: np.ndarray
    wheel_indentation: np.ndarray
    wheel_in_contact: np.ndarray
    wheel_irregularity: np.ndarray
    wheel_rail_deflection: np.ndarray
    wheel_wheelset_displacement: np.ndarray

    def __len__(self) -> int:
        return len(self.time)

    @classmethod
    def from_records(cls, out: np.ndarray, wheel_out: np.ndarray) -> "StepBatch":
        """From the kernel's ``(9, steps)`` records (rows in field order) and the per-wheel
        ``(6, steps, wheels)`` records (rows: the ``wheel_*`` fields in order)."""
        rows = [*out, *wheel_out]
        return cls(**{f.name: (rows[k] != 0.0 if f.name.endswith('in_contact') else rows[k].copy())
                      for k, f in enumerate(fields(cls))})

    @classmethod
    def joined(cls, batches: list[StepBatch]) -> StepBatch:
        """One batch of the records of ``batches`` (at least one) in order."""
        if len(batches) == 1:
            return batches[0]
        return cls(**{f.name: np.concatenate([getattr(b, f.name) for b in batches])
                      for f in fields(cls)})


class TrackVehicleModel:
    """Vehicle on a rail on a (possibly stepped) Winkler foundation, moving-element method.

    Parameters
    ----------
    config : Mapping
        Flat dotted-key configuration (see :mod:`rail_mem_sim.model.params`); validated here
        unless it is a :class:`~rail_mem_sim.model.config.Config` already.
        ``track.support = sleepers`` puts the rail on discrete seats (:mod:`.sleepers`).
    sleepers : SleeperTrack, optional
        The seats, in place of the configuration's sleeper keys.
    """

    def __init__(self, config: Mapping[str, Any], sleepers: SleeperTrack | None = None):
        self.config = validate(config)
        self._sleepers = sleepers
        self.reset()

    # -- set-up ---------------------------------------------------------------------------
    def reset(self) -> None:
        """Steady-state start at the current parameters: moving-frame static deflection
        under the static wheel loads at the initial speed, vehicle in static equilibrium on
        it, at travel s = 0."""
        cfg = self.config
        self.newmark = NewmarkConstants(cfg['solver.dt'])
        self.rail = MovingElementRail(cfg, self.newmark)
        self.vehicle = build_vehicle(cfg, self.newmark)
        self.moving_force = cfg['vehicle.model'] == 'moving_force'
        self.sleepers = self._sleepers or SleeperTrack.from_config(cfg)
        self.seats = None                  # the seats' arrays (sleepers.SeatState) on sleepers
        self.wheel_offsets = wheel_offsets(cfg)
        self.static_loads = self.vehicle.static_loads.copy()
        self.static_load = float(self.static_loads[0])
        self.hertz = hertz_constant(cfg['contact.young_modulus'], cfg['contact.poisson_ratio'],
                                    cfg['contact.wheel_radius'], cfg['contact.rail_radius'])
        self.linear = cfg['contact.model'] == 'linear'
        self.contact_stiffnesses = np.array([linear_constant(self.hertz, w) for w in self.static_loads])
        self.contact_stiffness = float(self.contact_stiffnesses[0])
        self._spec, self._terms = railhead_from_config(cfg)
        self._wheels = np.zeros((self.wheel_count, kernel.W_COLUMNS))
        self._wheels[:, kernel.W_OFFSET] = self.wheel_offsets
        self._wheels[:, kernel.W_CONSTANT] = self.contact_stiffnesses if self.linear else self.hertz
        self._wheels[:, kernel.W_STATIC_LOAD] = self.static_loads
        length, depth, start, period, wheel = defects.flat_of(cfg)
        if length > 0.0:        # checked: the flat is not under its wheel at the start
            self._wheels[wheel, kernel.W_FLAT_LENGTH:kernel.W_FLAT_PERIOD + 1] = (length, depth, start,
                                                                                  period)
        self._defects = cfg if defects.refined(cfg) else None   # the fine step's defects
        self._timing = np.array([-math.inf, defects.fine_after(cfg, self.wheel_count)])
        self._steppers, self._m = {}, 1
        self.stiffness_ratio = cfg['transition.stiffness_ratio']
        self._par = self._parameters()
        self._state = np.zeros(kernel.N_STATE)
        self._state[[kernel.T_SPEED, kernel.T_TARGET]] = cfg['vehicle.speed']
        self._state[kernel.T_AMPLITUDE] = cfg['irregularity.amplitude']
        self.wheel_episodes = WheelEpisodes(self.wheel_offsets)
        self.episodes = self.wheel_episodes.trackers[0]      # the leading wheel's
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
                  kernel.P_MAX_ACCEL: cfg['vehicle.max_acceleration'],
                  kernel.P_DISTANCE: cfg['solver.distance'] or math.inf,   # 0: endless
                  kernel.P_LAW: law, kernel.P_BAND_SPEED: math.nan, kernel.P_BAND_ACCEL: math.nan}
        par = np.zeros(kernel.N_PAR)
        par[list(values)] = list(values.values())
        return par

    def _configure(self) -> None:
        """(Re)build all matrices for the current speed, acceleration and foundation."""
        self.profile = profile_from_config(self.config, self.stiffness_ratio)
        self._par[[kernel.P_BAND_SPEED, kernel.P_BAND_ACCEL]] = self.speed, self.acceleration
        if self.sleepers is None:
            self.rail.configure(self.profile, self.position, self.speed, self.acceleration)
            return
        # on sleepers the profile scales the seats' ballast and subgrade; the rail has none
        rail, old = self.rail, self.seats
        rail.configure(self.profile.without_foundation(), self.position, self.speed,
                       self.acceleration)
        seats = seat_state(self.sleepers, self.newmark, rail.n_dof, rail.length,
                           self.profile.points,
                           self.profile.stiffness / self.config['foundation.stiffness'],
                           self.config['transition.damping_rule'] == 'sqrt_stiffness',
                           rail.deflection_shape)
        if old is not None and old.coef.shape == seats.coef.shape:   # a run-time change: the seats stay
            for new, kept in zip(seats[4:-1], old[4:-1]):
                new[:] = kept
            for j in range(*seats.window):
                seat_constants(seats, j)
        move_window(seats, self.position + rail.nodes[0], rail.length)
        self.seats = seats

    def _static_deflection(self) -> tuple[np.ndarray, np.ndarray | float]:
        """Moving-frame static deflection under the static wheel loads at the current speed
        and the rail's acceleration (m/s^2, 0 on a continuous track, where this is a steady
        state); on sleepers on the seats' series springs (:func:`~.sleepers.static_start`)."""
        rail = self.rail
        if self.sleepers is None:
            return rail.static_deflection(self.speed, self.static_loads), 0.0
        nm, v, bands = self.newmark, self.speed, rail.state.bands
        stiffness = (bands[kernel.S0] - nm.c_a * bands[kernel.MASS] - nm.c_v * bands[kernel.D0]
                     + v * (bands[kernel.S1] - nm.c_v * bands[kernel.D1]) + v * v * bands[kernel.S2])
        load = np.zeros(rail.n_dof)
        load[rail.state.contact_dofs] = self.static_loads
        start = static_start(self.seats, stiffness, bands[kernel.MASS], rail.state.free, load,
                            self.position, v, rail.nodes[0], rail.element_length, nm)
        rows = self.seats.seat[seat_slots(self.seats)]
        self._static_supports = (float(rows[:, sl.BALLAST].max()), float(rows[:, sl.BALLAST].max()))
        return start

    def _static_start(self) -> None:
        rail, veh = self.rail, self.vehicle
        u, acceleration = self._static_deflection()
        rail.state.u[:] = u
        p, q = rail.history_buffer
        p[:], q[:] = self.newmark.history(u, 0.0, acceleration)
        loads = self.static_loads
        delta = (loads / self.contact_stiffnesses if self.linear
                 else np.array([hertz_indentation(w, self.hertz) for w in loads]))
        railheads = np.array([railhead(r, self._spec, self._terms) for r in self.wheel_offsets])
        veh.set_static(u[rail.state.contact_dofs] + delta - railheads)
        self._state[kernel.T_FORCE], self._state[kernel.T_DELTA] = loads[0], delta[0]
        self._forces = loads.copy()
        self._vehicle = veh.kernel_state()

    # -- run-time changes -----------------------------------------------------------------
    def reconfigure(self, config: Config) -> None:
        """Take a new validated configuration, applying its run-time keys from the next step
        on: a new ``vehicle.speed`` is ramped to at ``vehicle.max_acceleration``, a new
        ``transition.stiffness_ratio`` rebuilds the matrices, a new irregularity amplitude
        applies at once; every other key shapes the next :meth:`reset` only. Refused (and
        nothing changed) when a speed ramp still under way is too fast for the new track:
        the configuration knows the target speed, not the speed the vehicle has now."""
        old = self.config
        ratio = config['transition.stiffness_ratio']
        if ratio != self.stiffness_ratio:
            v_cr = critical_speed(softest_stiffness(config), config['rail.flexural_rigidity'],
                                  config['rail.mass_per_length'])
            if self.speed >= v_cr:
                raise ConfigError(f'transition.stiffness_ratio={ratio!r} is out of range while '
                                  f'the vehicle still runs at {self.speed:.6g} m/s: the critical '
                                  f'speed of the new track is {v_cr:.6g} m/s')
        self.config = config
        if config['vehicle.speed'] != old['vehicle.speed']:
            self._state[kernel.T_TARGET] = config['vehicle.speed']
        if config['irregularity.amplitude'] != old['irregularity.amplitude']:
            self._state[kernel.T_AMPLITUDE] = config['irregularity.amplitude']
        if ratio != self.stiffness_ratio:
            self.stiffness_ratio = ratio
            self._configure()
            self._steppers = {}             # the other time steps' matrices are rebuilt on use

    def set_target_speed(self, speed: float) -> None:
        """Ramp to ``speed`` (m/s) at ``vehicle.max_acceleration``; must be in (0, v_cr)."""
        self.reconfigure(self.config.updated({'vehicle.speed': speed}))

    def set_stiffness_ratio(self, ratio: float) -> None:
        """Change k2/k1 beyond the transition now (rebuilds the matrices). Works on the
        two-segment shorthand (``transition.*``), not on ``track.segments``."""
        if self.config['track.segments']:
            raise ConfigError(f'transition.stiffness_ratio={ratio!r} cannot be set at run time on a '
                              f'track.segments profile: the run-time change works on the '
                              f'two-segment shorthand transition.position/transition.stiffness_ratio')
        self.reconfigure(self.config.updated({'transition.stiffness_ratio': ratio}))

    def set_irregularity_amplitude(self, amplitude: float) -> None:
        """Change the irregularity amplitude a (m) from the next step on."""
        self.reconfigure(self.config.updated({'irregularity.amplitude': amplitude}))

    # -- read-out -------------------------------------------------------------------------
    time = property(lambda self: float(self._state[kernel.T_TIME]), doc='Time (s).')
    position = property(lambda self: float(self._state[kernel.T_POSITION]),
                        doc='Contact position s (m from the start of travel).')
    speed = property(lambda self: float(self._state[kernel.T_SPEED]), doc='Speed (m/s).')
    acceleration = property(lambda self: float(self._state[kernel.T_ACCEL]),
                            doc='Acceleration over the last step (m/s^2).')
    target_speed = property(lambda self: float(self._state[kernel.T_TARGET]),
                            doc='Speed the ramp heads for (m/s).')
    irregularity_amplitude = property(lambda self: float(self._state[kernel.T_AMPLITUDE]),
                                      doc='Irregularity amplitude a (m).')
    contact_force = property(lambda self: float(self._state[kernel.T_FORCE]),
                             doc='Contact force of the last step (N, >= 0 for Hertz).')
    indentation = property(lambda self: float(self._state[kernel.T_DELTA]),
                           doc='Indentation of the last step (m, compression +).')

    @property
    def intervals(self) -> int:
        """Steps of ``solver.dt`` the run has covered (``steps`` counts the records, fine steps
        included: the two differ once a flat or a vee dip has passed a wheel)."""
        return int(round(self.time / self.config['solver.dt']))

    @property
    def wheel_count(self) -> int:
        """Number of wheels on the rail (1 for the sprung mass and a single moving force)."""
        return len(self.wheel_offsets)

    @property
    def contact_forces(self) -> np.ndarray:
        """Contact force of every wheel at the last step (N, leading first)."""
        return self._forces.copy()

    @property
    def u(self) -> np.ndarray:
        """Rail displacement DOFs (m, down +; rotations times the element length)."""
        return self.rail.state.u

    @property
    def finished(self) -> bool:
        """True once the contact point has travelled ``solver.distance`` (never if it is 0)."""
        distance = self.config['solver.distance']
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
        """Loss-of-contact episodes of the leading wheel since the start (the one in progress
        included)."""
        return self.episodes.count

    @property
    def episode_counts(self) -> list[int]:
        """Loss-of-contact episodes of every wheel since the start, leading first."""
        return self.wheel_episodes.counts

    def rail_profile(self) -> tuple[np.ndarray, np.ndarray]:
        """Moving coordinates r (m) of the nodes and the rail deflection there (m, down +)."""
        return self.rail.nodes.copy(), self.u[0::2].copy()

    def seat_state(self) -> dict[str, np.ndarray]:
        """Every rail seat in the mesh, rearmost first (empty on a continuous track): track
        position ``x`` and mesh coordinate ``r = x - s`` (m), sleeper and ballast displacement
        (m, down +), pad and ballast force (N, compression +)."""
        seats = self.seats
        if self.sleepers is None:
            return {key: np.zeros(0) for key in ('x', 'r', 'sleeper', 'ballast_mass', 'pad_force',
                                                 'ballast_force')}
        x, rows = seat_positions(seats), seats.seat[seat_slots(seats)]
        return {'x': x, 'r': x - self.position, 'sleeper': rows[:, sl.Z].copy(),
                'ballast_mass': rows[:, sl.W].copy(), 'pad_force': rows[:, sl.PAD].copy(),
                'ballast_force': rows[:, sl.BALLAST].copy()}

    def supports(self) -> dict | None:
        """The support loads of a sleeper track (None on a continuous one): the largest pad
        and ballast force since the start (N), the seat position x (m) and the time (s) where
        each occurred, and their static values under the static wheel loads at the start."""
        if self.sleepers is None:
            return None
        stats = self.seats.stats
        return {'max_pad_force_n': float(stats[sl.S_PAD]), 'max_pad_force_x_m': float(stats[sl.S_PAD_X]),
                'max_pad_force_time_s': float(stats[sl.S_PAD_T]),
                'max_ballast_force_n': float(stats[sl.S_BALLAST]),
                'max_ballast_force_x_m': float(stats[sl.S_BALLAST_X]),
                'max_ballast_force_time_s': float(stats[sl.S_BALLAST_T]),
                'static_pad_force_n': self._static_supports[0],
                'static_ballast_force_n': self._static_supports[1]}

    def vehicle_state(self) -> dict:
        """Displacement/velocity/acceleration of every vehicle DOF (down +, pitch nose-down +,
        SI): car body, bogie, wheelset for the sprung mass; see :mod:`.vehicle` for the half car."""
        return self.vehicle.state()

    # -- stepping -------------------------------------------------------------------------
    def advance(self, n_steps: int) -> StepBatch:
        """Advance up to ``n_steps`` time steps of ``solver.dt`` (fewer if ``solver.distance``
        is reached). While a flat or a vee dip passes a wheel, steps of ``solver.dt`` are taken
        as medium and fine steps (:mod:`.refine`), one record each: the batch is then longer."""
        if self._defects is None:
            return self._advance(n_steps)
        batches, left = [], n_steps
        while left > 0 and not self.finished:
            m1, m2 = defects.levels(self._defects, max(self.speed, self.target_speed))
            if m1 * m2 == 1:                # solver.dt is fine enough for the defects here
                self._use(1)
                batch, covered = self._advance(left), None
            else:
                rows = kernel.OUT_ROWS + kernel.WHEEL_ROWS * self.wheel_count
                room = max(1, CHUNK_BYTES // (8 * rows) - max(WINDOW_RECORDS, 2 * m1 * m2))
                batch, covered = self._advance_refined(m1, m2, min(left, room))
                if not covered and not self.finished:
                    raise RuntimeError(f'no step taken at s = {self.position:.9g} m (fine window)')
            left -= len(batch) if covered is None else covered
            batches.append(batch)
        return StepBatch.joined(batches) if batches else self._advance(0)

    def _advance_refined(self, m1: int, m2: int, intervals: int) -> tuple[StepBatch, int]:
        """Up to ``intervals`` steps of ``solver.dt``, the windows at the medium step
        ``solver.dt/m1`` and the fine step ``solver.dt/(m1 m2)`` (:func:`.refine.advance_refined`):
        the records and the steps of solver.dt done."""
        divisions = (1, m1, m1 * m2)
        if self._m not in divisions:        # the steps changed with the speed: go on at solver.dt
            self._use(1)
        steppers = []
        for m in divisions:             # m1 may be 1: the medium step is solver.dt
            if m != self._m and m not in self._steppers:
                self._steppers[m] = self._build_stepper(m)
            steppers.append(self._stepper() if m == self._m else self._steppers[m])
        s = self.position
        reach = max(self.speed, self.target_speed) * self.config['solver.dt'] * (1.0 + 1e-9) + 1e-9
        ahead = defects.passages(self._defects, self.wheel_offsets, s, s + reach * (intervals + 2))
        passages = np.array([(p.start, p.end) for p in ahead], dtype=float).reshape(-1, refine.PASS_COLUMNS)
        capacity = intervals + max(WINDOW_RECORDS, 2 * m1 * m2)
        out = np.empty((kernel.OUT_ROWS, capacity))
        wheel_out = np.empty((kernel.WHEEL_ROWS, capacity, self.wheel_count))
        levels = [dict(zip(_STEPPER, stepper)) for stepper in steppers]
        args = [value for level in levels for value in (level['rail'].state, level['_vehicle'], level['_par'])]
        args += [self._state, self._wheels, self._spec, self._terms, self._forces, out, wheel_out,
                 intervals, m1, m2, passages, self._timing, divisions.index(self._m)]
        if self.seats is not None:
            args += [level['seats'] for level in levels]
        done, covered, bad, level = refine.advance_refined(*args)
        self._hold(divisions[level])
        return self._records(out[:, :done], wheel_out[:, :done], bad), covered

    def _stepper(self) -> tuple:
        return tuple(getattr(self, name) for name in _STEPPER)

    def _hold(self, m: int) -> None:
        """The step ``solver.dt / m`` holds the state now (the compiled stepping changed to it):
        make it the model's."""
        if m != self._m:
            self._steppers[self._m] = self._stepper()
            for name, value in zip(_STEPPER, self._steppers.pop(m)):
                setattr(self, name, value)
            self._m = m

    def _use(self, m: int) -> None:
        """Step at ``solver.dt / m`` from now on: that step's matrices (built once, kept), the
        rail's, the seats' and the vehicle's Newmark history carried over as displacement,
        velocity and acceleration (:func:`.refine.switch`, docs/THEORY.md §16)."""
        if m == self._m:
            return
        old = dict(zip(_STEPPER, self._stepper()))
        self._steppers[self._m] = self._stepper()
        new = self._steppers.pop(m, None) or self._build_stepper(m)
        for name, value in zip(_STEPPER, new):
            setattr(self, name, value)
        self._m = m
        args = (old['rail'].state, old['_vehicle'], old['_par'], self.rail.state, self._vehicle,
                self._par, self._state)
        bad = (refine.switch(*args) if self.seats is None
               else refine.switch(*args, old['seats'], self.seats))
        if bad >= 0:
            raise np.linalg.LinAlgError(f'zero pivot in column {bad} of the effective matrix '
                                        f'at t = {self.time:.6g} s')

    def _build_stepper(self, m: int) -> tuple:
        """The matrices and histories of a time step ``solver.dt / m``, at the current state."""
        kept = self._stepper()
        self.newmark = NewmarkConstants(self.config['solver.dt'] / m)
        self.rail = kept[_STEPPER.index('rail')].at_step(self.newmark)
        self.vehicle = build_vehicle(self.config, self.newmark)
        self._vehicle, self._par, self.seats = self.vehicle.kernel_state(), self._parameters(), None
        self._configure()
        built = self._stepper()
        for name, value in zip(_STEPPER, kept):
            setattr(self, name, value)
        return built

    def _advance(self, n_steps: int) -> StepBatch:
        """Up to ``n_steps`` steps of the current time step."""
        out = np.empty((kernel.OUT_ROWS, n_steps))
        wheel_out = np.empty((kernel.WHEEL_ROWS, n_steps, self.wheel_count))
        args = (self.rail.state, self._vehicle, self._par, self._state, self._wheels, self._spec,
                self._terms, self._forces, out, wheel_out, n_steps)
        # without seats numba compiles the continuous track's step alone
        done, bad = kernel.advance(*args) if self.seats is None else kernel.advance(*args, self.seats)
        return self._records(out[:, :done], wheel_out[:, :done], bad)

    def _records(self, out: np.ndarray, wheel_out: np.ndarray, bad: int) -> StepBatch:
        """The batch of the kernel's records, counted and tracked; a kernel's failure raised."""
        self.steps += out.shape[1]
        batch = StepBatch.from_records(out, wheel_out)
        self.wheel_episodes.update(batch.position, batch.wheel_in_contact, batch.time)
        if bad == kernel.NOT_CONVERGED:
            raise RuntimeError(f'the coupled contact solve of {self.wheel_count} wheels did not '
                               f'converge in {MAX_SWEEPS} sweeps at t = {self.time:.6g} s')
        if bad >= 0:
            raise np.linalg.LinAlgError(f'zero pivot in column {bad} of the effective matrix '
                                        f'at t = {self.time:.6g} s')
        return batch
