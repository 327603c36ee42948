"""Test helper: resume a paused sim_node and wait until its run has finished."""
import sys
import time

import rclpy
from std_srvs.srv import SetBool

from rail_mem_sim_msgs.msg import SimStatus


def main():
    rclpy.init()
    node = rclpy.create_node('sim_test_driver')
    finished = []
    node.create_subscription(SimStatus, 'sim/status',
                             lambda m: finished.append(m) if m.finished else None, 10)
    client = node.create_client(SetBool, 'sim/pause')
    if not client.wait_for_service(timeout_sec=20.0):
        sys.exit('sim/pause did not appear')
    # Give the recorder time to match sim_node's publishers before the first step.
    time.sleep(1.0)
    future = client.call_async(SetBool.Request(data=False))
    rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
    deadline = time.monotonic() + 45.0
    while not finished and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.try_shutdown()
    sys.exit(0 if finished else 'sim_node did not finish its run')


if __name__ == '__main__':
    main()
