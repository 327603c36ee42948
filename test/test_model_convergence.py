"""Mesh and time-step convergence of the coupled Hertz model on an irregular track."""
from rail_mem_sim.model.params import load_config
from rail_mem_sim.model.solver import TrackVehicleModel

BASE = {'irregularity.amplitude': 0.0005, 'irregularity.ramp_length': 1.0,
        'transition.stiffness_ratio': 1.0, 'solver.distance': 10.0}


def _max_force(**overrides):
    model = TrackVehicleModel(load_config(overrides={**BASE, **overrides}))
    return model.advance(10**6).contact_force.max()


def test_mesh_convergence():
    # Cubic Hermite elements: the error should fall by far more than the factor 2 of a first-order
    # method when the element is halved; the paper's 600 elements must be within 1e-4 relative.
    ref = _max_force(**{'mesh.elements': 1200})
    e300 = abs(_max_force(**{'mesh.elements': 300}) - ref)
    e600 = abs(_max_force(**{'mesh.elements': 600}) - ref)
    assert e600 < e300 / 4.0
    assert e600 < 1e-4 * ref


def test_time_step_convergence_is_second_order():
    # Newmark average acceleration is second order: halving dt divides successive differences
    # by ~4; accept >= 3 to allow for the not yet asymptotic coarsest step.
    forces = [_max_force(**{'solver.dt': dt}) for dt in (1e-3, 5e-4, 2.5e-4)]
    d1, d2 = abs(forces[0] - forces[1]), abs(forces[1] - forces[2])
    assert d1 / d2 > 3.0
