# Default parameter set of rail_mem_sim (per wheel). Keys and ranges: rail_mem_sim/model/params.py.
# Provenance is given per value. None of these values is from Koh et al. (2003): their train
# parameters are not available to this project.
vehicle:
  model: sprung_mass
  speed: 90.0                 # m/s; Ang et al. (2014) run 50, 70 and 90 m/s
  max_acceleration: 5.0       # m/s^2; project choice, bounds run-time speed ramps
  car_body_mass: 2000.0       # kg; project's light sprung-mass set (docs/THEORY.md §3)
  bogie_mass: 300.0           # kg; project set (docs/THEORY.md §3)
  wheelset_mass: 940.0        # kg; project set (docs/THEORY.md §3)
  secondary_stiffness: 1.2e5  # N/m; project set (docs/THEORY.md §3)
  secondary_damping: 1.25e4   # N s/m; project set (docs/THEORY.md §3)
  primary_stiffness: 1.0e6    # N/m; project set (docs/THEORY.md §3)
  primary_damping: 5.0e3      # N s/m; project set (docs/THEORY.md §3)
rail:
  flexural_rigidity: 6.12e6   # N m^2; UIC 60 / 60E1 rail, as used by Ang et al.
  mass_per_length: 60.34      # kg/m; UIC 60 / 60E1 rail
foundation:
  stiffness: 1.0e7            # N/m^2; Ang et al. (2014)
  damping_ratio: 0.1          # -; Ang et al. (2014), c = 2 zeta sqrt(k m)
transition:
  position: 45.0              # m; Table 5 run layout, docs/THEORY.md §7
  stiffness_ratio: 1.0        # -; 1 = uniform track (no transition)
  damping_rule: sqrt_stiffness  # docs/THEORY.md §2 default: c2 = 2 zeta sqrt(k2 m)
contact:
  model: hertz
  young_modulus: 2.1e11       # Pa; steel, Ang et al. (2014)
  poisson_ratio: 0.3          # -; steel, Ang et al. (2014)
  wheel_radius: 0.46          # m; Ang et al. (2014)
  rail_radius: 0.30           # m; Ang et al. (2014)
irregularity:
  amplitude: 0.0005           # m; largest Table 5 amplitude of Ang et al. (2014)
  wavelength: 1.0             # m; Ang et al. (2014)
  ramp_length: 3.0            # m; x_c, not given in the paper: project choice (docs/THEORY.md §5)
mesh:
  length: 0.0                 # m; 0 = automatic: 30 m beyond the outer wheels (60 m for one wheel: Ang et al. (2014))
  elements: 0                 # -; 0 = automatic: 0.1 m elements (600 for one wheel: Ang et al. (2014) convergence choice)
solver:
  dt: 0.0005                  # s; Ang et al. (2014) convergence choice
  distance: 90.0              # m; x0 + 45 m, Table 5 layout (docs/THEORY.md §7)
analysis:
  window_reference: transition  # episodes counted from x0 - 5 m (docs/THEORY.md §7)
  window_offset: -5.0         # m
  sustained_window: 15.0      # m; class S if an episode starts in the last 15 m
gravity: 9.81                 # m/s^2; standard value
