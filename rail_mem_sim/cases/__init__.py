"""What to run, without running it: the paper's grids expanded into validated configurations
(:mod:`.grids`) and param_node's schedules (:mod:`.schedules`). ROS-free; no solver import."""
