"""Spinning a node until the user or the system stops it."""
from __future__ import annotations

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node


def spin_until_shutdown(node: Node) -> None:
    """``rclpy.spin`` that returns quietly on Ctrl-C and SIGTERM.

    rclpy's signal handler shuts the context down from another thread; depending on where the
    executor is at that moment it raises ExternalShutdownException or, while it builds its wait
    set, a plain RCLError. Any error while the context is still valid is a real one and is raised.
    """
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if node.context.ok():
            raise
