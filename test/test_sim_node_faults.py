"""Numerical trouble in a running sim_node pauses the run and reports it; the node lives on.

The node runs in this process so that the test can corrupt the rail state the way a diverged
integration would (NaN in the Newmark history); everything after that is the node's own code.
"""
from __future__ import annotations

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')

from std_srvs.srv import SetBool, Trigger  # noqa: E402

from rail_mem_sim.nodes.sim_node import SimNode  # noqa: E402


@pytest.fixture
def node():
    rclpy.init(args=['--ros-args', '-p', 'solver.distance:=2000.0', '-p', 'real_time_factor:=0.0'])
    sim = SimNode()
    yield sim
    sim.destroy_node()
    rclpy.shutdown()


def test_nan_in_the_state_pauses_with_the_error(node):
    node._tick()
    steps = node.model.steps
    assert steps > 0 and not node.paused
    history, _ = node.model.rail.history_buffer
    history[:] = np.nan
    node._tick()
    assert node.paused
    assert 'numerical failure' in node.last_error and 'non-finite' in node.last_error
    # Paused: further ticks take no steps, and resuming is refused until a reset.
    held = node.model.steps
    node._tick()
    assert node.model.steps == held
    response = node._on_pause(SetBool.Request(data=False), SetBool.Response())
    assert not response.success and 'sim/reset' in response.message
    response = node._on_reset(Trigger.Request(), Trigger.Response())
    assert response.success and not node.last_error
    node._on_pause(SetBool.Request(data=False), SetBool.Response())
    node._tick()
    assert node.model.steps > 0 and np.isfinite(node.model.contact_force)
