"""Stiffness transition and run-time changes."""
import numpy as np

from rail_mem_sim.model.params import load_config
from rail_mem_sim.model.solver import TrackVehicleModel

SMOOTH_STEP = {'irregularity.amplitude': 0.0, 'transition.stiffness_ratio': 8.0,
               'transition.position': 35.0, 'solver.distance': 45.0}


def _force_vs_distance_from_x0(**overrides):
    cfg = load_config(overrides={**SMOOTH_STEP, **overrides})
    batch = TrackVehicleModel(cfg).advance(10**6)
    return batch.position - cfg['transition.position'], batch.contact_force


def test_transition_result_independent_of_x0_position_in_element():
    # On a smooth track the response depends only on x - x0. x0 on a node of the fixed
    # sampling, inside an element, and at mid-element must agree to within the mesh error,
    # measured as the 600 vs 1200 element difference (plus the time-sampling interpolation).
    grid = np.linspace(-5.0, 8.0, 2001)
    ref = np.interp(grid, *_force_vs_distance_from_x0())
    fine = np.interp(grid, *_force_vs_distance_from_x0(**{'mesh.elements': 1200}))
    interp_err = np.max(np.abs(np.diff(ref))) / 2  # linear interpolation of a sampled curve
    mesh_err = np.max(np.abs(fine - ref))
    for x0 in (35.0237, 35.05):
        other = np.interp(grid, *_force_vs_distance_from_x0(**{'transition.position': x0}))
        assert np.max(np.abs(other - ref)) < mesh_err + interp_err


def test_transition_raises_the_force_and_follows_the_phases():
    model = TrackVehicleModel(load_config(overrides={**SMOOTH_STEP, 'solver.distance': 70.0}))
    phases = set()
    forces = []
    while not model.finished:
        forces.append(model.advance(50).contact_force)
        phases.add(model.transition_phase)
    assert phases == {1, 2, 3}
    assert np.concatenate(forces).max() > 1.01 * model.static_load


def test_speed_ramp_ends_at_requested_speed():
    # The ramp is exact: the last step takes the remainder, so the end speed matches to round-off.
    cfg = load_config(overrides={'irregularity.amplitude': 0.0, 'transition.stiffness_ratio': 1.0,
                                 'vehicle.max_acceleration': 20.0, 'solver.distance': 200.0})
    model = TrackVehicleModel(cfg)
    model.set_target_speed(70.0)
    batch = model.advance(4000)
    assert model.speed == 70.0 and model.acceleration == 0.0
    dv = np.diff(np.concatenate([[90.0], batch.speed])) / cfg['solver.dt']
    assert np.all(np.abs(dv) <= 20.0 * (1 + 1e-12))
    # positions integrate the ramped speed exactly (constant acceleration within a step)
    ds = np.diff(batch.position)
    assert np.allclose(ds, 0.5 * (batch.speed[:-1] + batch.speed[1:]) * cfg['solver.dt'], rtol=1e-12)


def test_runtime_ratio_and_amplitude_changes():
    model = TrackVehicleModel(load_config(overrides={'irregularity.amplitude': 0.0,
                                                     'transition.stiffness_ratio': 1.0}))
    model.advance(100)
    model.set_irregularity_amplitude(5e-4)
    model.set_stiffness_ratio(4.0)
    batch = model.advance(200)
    assert np.ptp(batch.contact_force) > 0.01 * model.static_load
