"""Steady-state start and the Hertz/linearised comparison."""
import numpy as np

from rail_mem_sim.model.params import load_config
from rail_mem_sim.model.solver import TrackVehicleModel


def test_smooth_uniform_track_stays_steady_for_one_second():
    # Issue 3: contact force within 1e-6 W of W over 1 s; the start is the exact discrete steady
    # state, so only round-off (~1e-11 W) remains.
    model = TrackVehicleModel(load_config(overrides={
        'irregularity.amplitude': 0.0, 'transition.stiffness_ratio': 1.0, 'solver.distance': 90.0}))
    batch = model.advance(2000)
    assert len(batch) == 2000
    assert np.max(np.abs(batch.contact_force - model.static_load)) < 1e-6 * model.static_load
    assert batch.in_contact.all()


def test_hertz_close_to_linear_on_near_smooth_track():
    # 0.05 mm amplitude at 90 m/s moves the force by ~4 % of W. The Hertz law differs from its
    # tangent by (3/8) eps^2 with eps = (2/3) dF/W ~ 0.027, i.e. ~3e-4 W: allow 1e-3 W.
    runs = {}
    for law in ('hertz', 'linear'):
        model = TrackVehicleModel(load_config(overrides={
            'contact.model': law, 'irregularity.amplitude': 5e-5,
            'transition.stiffness_ratio': 1.0, 'solver.distance': 20.0}))
        runs[law] = model.advance(10**6)
    w = model.static_load
    assert np.max(np.abs(runs['hertz'].contact_force - runs['linear'].contact_force)) < 1e-3 * w
    span = np.ptp(runs['hertz'].rail_deflection_contact)
    diff = np.abs(runs['hertz'].rail_deflection_contact - runs['linear'].rail_deflection_contact)
    assert diff.max() < 1e-2 * span
