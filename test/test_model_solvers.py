"""The linear solves of the Newmark step against direct solves of the assembled matrix."""
import numpy as np
import pytest

from rail_mem_sim.model import banded
from rail_mem_sim.model.beam import partial_integral_polynomials
from rail_mem_sim.model.foundation import locate
from rail_mem_sim.model.hermite import partial_integrals
from rail_mem_sim.model.params import load_config
from rail_mem_sim.model.solver import TrackVehicleModel

# Round-off bound for the solves: the effective matrix has condition ~1e3 and the reference
# (LAPACK band LU with partial pivoting) its own round-off, so 1e-12 relative leaves a margin
# of ~10x over the observed ~1e-13 while any real defect (one wrong block) shows as O(1).
SOLVE_RTOL = 1e-12
TRANSITION = {"transition.stiffness_ratio": 8.0, "transition.position": 31.0,
              "irregularity.amplitude": 3e-4, "solver.distance": 90.0}


def _relative_error(x, reference):
    return np.max(np.abs(x - reference)) / np.max(np.abs(reference))


def _model(**overrides):
    return TrackVehicleModel(load_config(overrides={**TRANSITION, **overrides}))


def test_split_element_polynomial_matches_quadrature():
    length = 0.1
    nn_poly, ndn_poly = partial_integral_polynomials(length)
    for xi0 in (0.0, 1e-9, 0.25, 0.5, 0.9, 1.0):
        powers = xi0 ** np.arange(1, len(nn_poly) + 1)
        nn, ndn = partial_integrals(length, 0.0, xi0)
        assert np.allclose(np.tensordot(powers, nn_poly, 1), nn, rtol=0, atol=1e-15 * length)
        assert np.allclose(np.tensordot(powers, ndn_poly, 1), ndn, rtol=0, atol=1e-15)


@pytest.mark.parametrize("factor", [banded.BandLU.factor, banded.BandLU.unpivoted,
                                    banded.BandUL.factor])
def test_unpivoted_factorisations_solve_the_band_matrix(factor):
    rail = _model().rail
    ab = rail.uniform_band(2)
    b = np.random.default_rng(1).standard_normal(rail.n_dof)
    assert _relative_error(factor(ab).solve(b), banded.PivotedBandSolver(ab).solve(b)) < SOLVE_RTOL


@pytest.mark.parametrize("offset", [
    0.05,            # inside the rear end element
    0.1,             # on the second node
    0.13,            # inside the second element (its front neighbour is clamped-free)
    29.95,           # just behind the contact node
    30.0,            # on the contact node
    30.0004,         # just ahead of it, inside the contact node's element
    30.3,            # on a node ahead of the contact point
    59.85,           # inside the element before the last
    59.999,          # inside the front end element
])
def test_twisted_solve_is_the_direct_solve_of_the_current_matrix(offset):
    # Transition at r0 = r_start + offset (m from the rear end of the 60 m mesh).
    model = _model()
    rail, solver = model.rail, model._twisted
    assert solver is not None
    location = locate(rail.nodes[0] + offset, rail.nodes[0], rail.element_length, rail.elements)
    assert location.phase == 2
    rail.move_transition(location, update_band=False)
    # reference: the same matrix assembled afresh from every element block
    fresh = _model().rail
    fresh.configure(rail.speed, rail.acceleration, rail.props, location)
    reference = banded.PivotedBandSolver(fresh.keff_band)
    b = np.random.default_rng(2).standard_normal(rail.n_dof)
    b[rail.fixed_dofs] = 0.0
    solver.rhs[:] = b
    x, g = solver.solve(location, rail.eff_blocks[location.element])
    unit = np.zeros(rail.n_dof)
    unit[rail.contact_dof] = 1.0
    assert _relative_error(x, reference.solve(b)) < SOLVE_RTOL
    assert _relative_error(g, reference.solve(unit)) < SOLVE_RTOL


class _RefactoringModel(TrackVehicleModel):
    """The same model factoring the updated band matrix after every move of the transition."""

    def _configure(self):
        super()._configure()
        self._twisted = None
        self._rhs = np.zeros(self.rail.n_dof)
        self._factor()


def test_run_through_all_phases_matches_refactoring_every_step():
    # Smooth track (no loss of contact, so no chaotic amplification of round-off): the two
    # routes solve the same matrices and must agree to round-off over the whole passage.
    cfg = load_config(overrides={**TRANSITION, "irregularity.amplitude": 0.0, "solver.distance": 70.0})
    fast, slow = TrackVehicleModel(cfg), _RefactoringModel(cfg)
    assert fast._twisted is not None
    a, b = fast.advance(10**6), slow.advance(10**6)
    assert fast.transition_phase == 3
    assert np.max(np.abs(a.contact_force - b.contact_force)) < 1e-9 * fast.static_load
    assert _relative_error(fast.u, slow.u) < 1e-9


def test_speed_ramp_refactors_and_constant_speed_returns_to_twisted_solve():
    model = _model(**{"vehicle.max_acceleration": 20.0})
    model.advance(100)
    model.set_target_speed(80.0)
    model.advance(5)
    assert model.acceleration != 0.0 and model._twisted is None
    model.advance(1000)
    assert model.speed == 80.0 and model._twisted is not None
