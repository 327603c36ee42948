"""Thin rclpy adapters around the model: sim_node, param_node, recorder_node."""
