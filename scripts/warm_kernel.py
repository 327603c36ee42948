"""Compile the model's numba kernels once into the cache (NUMBA_CACHE_DIR), so that the nodes
and tests started next load them in seconds instead of each compiling them. numba keys its
cache by the source folder, so a new checkout compiles once; a warm cache returns at once."""
import sys
import time

from rail_mem_sim.model.params import load_config
from rail_mem_sim.model.solver import TrackVehicleModel

start = time.perf_counter()
model = TrackVehicleModel(load_config(overrides=['transition.position=20', 'solver.distance=25']))
model.advance(20)
model.set_target_speed(80.0)      # a ramp: the kinematics path of the step
model.advance(5)
# the sleeper track's step, and the refined stepping of a wheel flat on either track
for support in ('continuous', 'sleepers'):
    flat = ['wheel.flat_length=0.05', 'wheel.flat_position=0.5', 'solver.distance=1.2']
    TrackVehicleModel(load_config(overrides=[f'track.support={support}', *flat])).advance(10**4)
print(f'[setup] step kernels compiled or loaded from the numba cache in {time.perf_counter() - start:.1f} s',
      file=sys.stderr, flush=True)
