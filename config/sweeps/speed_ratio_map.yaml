# Loss of contact over speed and stiffness ratio at a 0.3 mm irregularity: ranges on both
# axes (6 x 5 = 30 cases), base values any schema key takes.
#   rail-mem-study sweep config/sweeps/speed_ratio_map.yaml --out results/speed_ratio
#   rail-mem-study sweep-report results/speed_ratio --field jump_count --out map.png
base:
  irregularity.amplitude: 3.0e-4
  solver.distance: 90.0
  vehicle.wheelset_mass: 940.0
mode: grid
axes:
  vehicle.speed: {start: 50.0, stop: 100.0, num: 6}          # m/s, both ends included
  transition.stiffness_ratio: {start: 1, stop: 9, step: 2}   # 1, 3, 5, 7, 9
report: {field: daf, x: vehicle.speed, y: transition.stiffness_ratio}
