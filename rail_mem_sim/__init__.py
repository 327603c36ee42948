"""rail_mem_sim: high-speed train-track dynamics by the moving element method, as ROS 2 nodes."""
