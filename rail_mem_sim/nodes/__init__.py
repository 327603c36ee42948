"""Thin rclpy adapters around the model: sim_node, param_node, recorder_node."""

#: What recorder_node logs once every topic it records has a matched publisher (the pipeline
#: waits for this line before it lets sim_node run).
MATCHED_ALL = 'matched publishers on all'
