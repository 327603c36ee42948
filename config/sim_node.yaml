# ROS parameters file for sim_node:
#   sim_node --ros-args --params-file config/sim_node.yaml
#   ros2 run rail_mem_sim sim_node --ros-args --params-file $(ros2 pkg prefix rail_mem_sim)/share/rail_mem_sim/config/sim_node.yaml
# Model values come from config_file (empty: the values of config/default.yaml, which are the
# schema defaults); any model parameter can also be set here by its dotted name, e.g. the
# commented lines below. Provenance of every model value: config/default.yaml.
/**:
  ros__parameters:
    rate_hz: 100.0                # Hz, timer and publishing rate
    real_time_factor: 1.0         # simulated s per wall-clock s; 0 = as fast as possible
    publish_when_finished: true   # keep publishing the final state after the run ends
    start_paused: false
    config_file: ""               # e.g. an absolute path to config/typical_car.yaml
    solver:
      distance: 0.0               # m; 0 = endless track (set a distance for a finite run)
    # vehicle:
    #   speed: 70.0
    # transition:
    #   stiffness_ratio: 8.0
    # irregularity:
    #   amplitude: 0.0003
