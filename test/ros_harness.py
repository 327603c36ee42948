"""Helpers for tests that run real nodes in their own processes and watch them over DDS.

The environment (ROS_DOMAIN_ID of the session, localhost discovery) comes from conftest.py
and is inherited by every process started here.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from collections import defaultdict
from pathlib import Path
from typing import Any, Callable, Iterable

import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Bool
from std_srvs.srv import SetBool, Trigger

from rail_mem_sim_msgs.msg import ContactState, RailDeflection, RunInfo, SimStatus, VehicleState

TOPICS = {
    'rail/deflection': RailDeflection,
    'vehicle/state': VehicleState,
    'contact/state': ContactState,
    'contact/jumping': Bool,
    'sim/status': SimStatus,
    '/clock': Clock,
}



def ros_session(make_node: Callable[[], Node]):
    """The body of a node fixture: rclpy initialised around one node, torn down after the
    test (use as ``yield from ros_session(Probe)``)."""
    rclpy.init()
    node = make_node()
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.shutdown()

def executable(name: str) -> list[str]:
    """The command line of one of the package's executables (as `ros2 run` would find it)."""
    path = shutil.which(name)
    assert path, f'{name} is not on PATH: source env.sh (scripts/setup_env.sh installs it)'
    return [path]


def start_node(name: str, *args: str, params: dict[str, Any] | None = None,
               log=None) -> subprocess.Popen:
    """Start a package executable with ``-p name:=value`` parameters."""
    cmd = executable(name) + list(args)
    if params:
        cmd += ['--ros-args'] + [a for k, v in params.items() for a in ('-p', f'{k}:={v}')]
    return subprocess.Popen(cmd, stdout=log or subprocess.PIPE, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, text=True, env=os.environ.copy())


def start_logged(name: str, log_path, *args: str, params: dict[str, Any] | None = None) -> subprocess.Popen:
    """:func:`start_node` with its output in ``log_path``, to be read while it runs."""
    with open(log_path, 'w') as log:
        return start_node(name, *args, params=params, log=log)


def wait_for_log(log_path, text: str, timeout: float) -> str:
    """The log once it contains ``text``; fails after ``timeout`` s with what it holds."""
    end = time.monotonic() + timeout
    while text not in (log := Path(log_path).read_text()):
        assert time.monotonic() < end, f'no {text!r} after {timeout} s in:\n{log}'
        time.sleep(0.1)
    return log


def stop(process: subprocess.Popen, sig: int = signal.SIGINT, timeout: float = 15.0) -> int:
    """Send ``sig`` and wait; kill and fail loudly if the process does not exit."""
    if process.poll() is None:
        process.send_signal(sig)
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
            raise AssertionError(f'{process.args[0]} ignored signal {sig} for {timeout} s')
    return process.returncode


class Probe(Node):
    """An independent plain-rclpy client: records every message with its arrival time."""

    def __init__(self, name: str = 'test_probe', topics: Iterable[str] = TOPICS) -> None:
        super().__init__(name)
        self.messages: dict[str, list] = defaultdict(list)
        self.arrivals: dict[str, list[float]] = defaultdict(list)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        for topic in topics:
            self.create_subscription(TOPICS[topic], topic, self._recorder(topic), qos)
        self.create_subscription(RunInfo, 'sim/run_info', self._recorder('sim/run_info'),
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                                            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.params = AsyncParameterClient(self, 'sim_node')
        self.reset_client = self.create_client(Trigger, 'sim/reset')
        self.pause_client = self.create_client(SetBool, 'sim/pause')

    def _recorder(self, topic: str) -> Callable:
        def record(msg) -> None:
            self.messages[topic].append(msg)
            self.arrivals[topic].append(time.monotonic())
        return record

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(self, timeout_sec=0.01)

    def wait_for(self, predicate: Callable[[], bool], timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while not predicate():
            assert time.monotonic() < end, f'timed out after {timeout} s waiting for {what}'
            rclpy.spin_once(self, timeout_sec=0.02)

    def latest(self, topic: str):
        return self.messages[topic][-1] if self.messages[topic] else None

    def wait_ready(self, timeout: float = 20.0) -> None:
        self.wait_for(lambda: self.latest('sim/status') is not None and self.params.services_are_ready()
                      and self.reset_client.service_is_ready() and self.pause_client.service_is_ready(),
                      timeout, 'sim_node to come up')

    def wait_matched(self, topics: Iterable[str], timeout: float = 20.0) -> None:
        """Until each topic's subscription has matched a publisher, then a moment for the
        publisher's side of the match (a volatile topic drops what precedes it)."""
        subs = [s for s in self.subscriptions if s.topic_name.lstrip('/') in {t.lstrip('/') for t in topics}]
        self.wait_for(lambda: all(s.get_publisher_count() > 0 for s in subs), timeout,
                      f'publishers on {", ".join(topics)}')
        self.spin_for(0.3)

    def _result(self, future, what: str):
        self.wait_for(future.done, 10.0, what)
        return future.result()

    def set_remote(self, **values):
        """Set sim_node parameters (dots written as __ in keyword names); returns the results."""
        params = [Parameter(k.replace('__', '.'), value=v) for k, v in values.items()]
        return self._result(self.params.set_parameters(params), 'set_parameters').results

    def get_remote(self, name: str):
        reply = self._result(self.params.get_parameters([name]), 'get_parameters')
        return parameter_value_to_python(reply.values[0])

    def reset(self):
        return self._result(self.reset_client.call_async(Trigger.Request()), 'sim/reset')

    def pause(self, paused: bool):
        return self._result(self.pause_client.call_async(SetBool.Request(data=paused)), 'sim/pause')


def stamp_seconds(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9
