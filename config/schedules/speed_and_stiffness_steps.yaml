# Timed run-time changes within one run: a speed change (ramped at vehicle.max_acceleration),
# then a stiffer track beyond the transition and a rougher rail, without a restart.
name: speed_and_stiffness_steps
description: example of timed parameter steps within one run
# The run's length: sim_node's own default is an endless track (solver.distance 0).
initial: {solver.distance: 90.0}
reset_first: true
until_finished: true
steps:
  - at_distance: 10.0
    set: {vehicle.speed: 70.0}
  - at_distance: 30.0
    set: {transition.stiffness_ratio: 4.0}
  - at_time: 0.8
    set: {irregularity.amplitude: 0.001}
