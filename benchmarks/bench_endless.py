"""sim_node on an endless track (solver.distance = 0) as fast as possible: distance and memory.

Starts sim_node in its own process at ``real_time_factor:=0`` and reads its ``sim/status``
over DDS, for ``--seconds`` of wall time; prints the distance travelled and the node's resident
memory (RSS) after 10 s and at the end. Nothing per step may grow in the node or the model, so
the RSS stays flat:

    source env.sh && python benchmarks/bench_endless.py            # 60 s
    python benchmarks/bench_endless.py --seconds 20

Exit code 1 if the run does not pass 10 x the old 90 m run, finishes, or its RSS changes by 5 %
or more between 10 s and the end.
"""
from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import time

import psutil
import rclpy
from rclpy.node import Node

from rail_mem_sim_msgs.msg import SimStatus

OLD_RUN_M = 90.0
FIRST_MARK_S = 10.0


def rss_mib(process: psutil.Process) -> float:
    return process.memory_info().rss / 2**20


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--seconds', type=float, default=60.0, help='wall time to run (default 60 s)')
    options = p.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    sim = subprocess.Popen([shutil.which('sim_node') or 'sim_node', '--ros-args', '-p', 'real_time_factor:=0.0',
                            '-p', 'solver.distance:=0.0', '-p', 'irregularity.amplitude:=5e-5'],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL)
    rclpy.init()
    node = Node('bench_endless')
    latest: list[SimStatus] = []     # the last status only

    def keep(msg: SimStatus) -> None:
        latest[:] = [msg]
    node.create_subscription(SimStatus, 'sim/status', keep, 10)
    try:
        while not latest:
            assert sim.poll() is None, 'sim_node stopped'
            rclpy.spin_once(node, timeout_sec=0.1)
        process, start, marks = psutil.Process(sim.pid), time.monotonic(), {}
        for mark in (FIRST_MARK_S, options.seconds):
            while time.monotonic() - start < mark:
                rclpy.spin_once(node, timeout_sec=0.1)
            marks[mark] = (latest[-1].distance, latest[-1].step_count, rss_mib(process))
            print(f'  {mark:5.1f} s: {marks[mark][0]:10.1f} m, RSS {marks[mark][2]:.1f} MiB',
                  file=sys.stderr, flush=True)
        finished = latest[-1].finished
    finally:
        node.destroy_node()
        rclpy.shutdown()
        sim.send_signal(signal.SIGINT)
        sim.wait(timeout=15)
    (d10, _, rss10), (d_end, steps, rss_end) = marks[FIRST_MARK_S], marks[options.seconds]
    growth = (rss_end - rss10) / rss10
    print(f'sim_node endless run, as fast as possible: {d_end:.0f} m in {options.seconds:g} s '
          f'({d_end / OLD_RUN_M:.0f} x the old {OLD_RUN_M:g} m run), {steps} steps, finished={finished}')
    print(f'RSS after {FIRST_MARK_S:g} s: {rss10:.1f} MiB (at {d10:.0f} m); after {options.seconds:g} s: '
          f'{rss_end:.1f} MiB; change {100 * growth:+.2f} %')
    return 0 if d_end > 10 * OLD_RUN_M and abs(growth) < 0.05 and not finished else 1


if __name__ == '__main__':
    sys.exit(main())
