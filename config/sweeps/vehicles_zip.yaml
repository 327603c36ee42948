# Three vehicles, each a set of values that belong together (mode: zip pairs the i-th value
# of every axis), over the Table 5 transition at n = 4.
base: {vehicle.speed: 90.0, solver.distance: 90.0, transition.stiffness_ratio: 4.0}
mode: zip
axes:
  vehicle.wheelset_mass: [658.0, 940.0, 1200.0]      # kg per wheel
  vehicle.primary_stiffness: [0.8e6, 1.0e6, 1.4e6]   # N/m
report: {field: daf, x: vehicle.wheelset_mass}
