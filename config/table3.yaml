# Table 3 of Ang et al. (2014): uniform foundation, classes by amplitude x speed.
# Layout (docs/THEORY.md §7): 1 s of travel is speed-dependent, so the run length is set per
# speed as distance = speed * 1 s by the study (key run.duration); episodes counted from the start.
# Read with rail_mem_sim.model.params.load_grid("config/table3.yaml").
base: default.yaml
config:
  transition.stiffness_ratio: 1.0
  analysis.window_reference: start
  analysis.window_offset: 0.0
  analysis.sustained_window: 15.0
run:
  duration: 1.0               # s of travel; solver.distance = vehicle.speed * duration
grid:
  irregularity.amplitude: [0.00005, 0.002, 0.004]   # m
  vehicle.speed: [50.0, 70.0, 90.0]                 # m/s
# The paper's published classes for these cells: rail_mem_sim/model/paper.py (one source).
