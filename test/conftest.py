"""Test-session settings shared by every test.

DDS stays on this machine and each test session gets a domain id of its own, so that parallel
sessions (or a developer's running simulator) never see each other's traffic. Subprocesses
started by the tests inherit these variables.
"""
import os

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
# Data over UDP on loopback, not Fast DDS shared memory: tests SIGKILL participants on purpose,
# and a killed participant's shared-memory segments were seen to starve the next ones of data.
os.environ['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
if 'RAIL_MEM_SIM_TEST_DOMAIN' not in os.environ:
    # Domain ids 1..100 keep Fast DDS ports valid; the pid spreads concurrent sessions.
    os.environ['RAIL_MEM_SIM_TEST_DOMAIN'] = str(1 + os.getpid() % 100)
os.environ['ROS_DOMAIN_ID'] = os.environ['RAIL_MEM_SIM_TEST_DOMAIN']
