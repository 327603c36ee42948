"""Thin rclpy adapters around the model: sim_node, param_node, recorder_node, the replay."""

#: What recorder_node logs once every topic it records has a matched publisher (its
#: ``--ready-file`` appears at the same moment).
MATCHED_ALL = 'matched publishers on all'
