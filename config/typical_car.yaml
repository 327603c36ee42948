# "Typical high-speed car" preset (docs/THEORY.md §10), per wheel. Only the masses differ from
# default.yaml; they are round values for a high-speed passenger car, not Koh et al.'s.
# Use with: load_config("config/typical_car.yaml") (unlisted keys keep their defaults).
vehicle:
  car_body_mass: 5500.0       # kg; preset value (docs/THEORY.md §10)
  bogie_mass: 600.0           # kg; preset value (docs/THEORY.md §10)
  wheelset_mass: 940.0        # kg; same as default (docs/THEORY.md §3)
  secondary_stiffness: 1.2e5  # N/m; same springs as default
  secondary_damping: 1.25e4   # N s/m
  primary_stiffness: 1.0e6    # N/m
  primary_damping: 5.0e3      # N s/m
