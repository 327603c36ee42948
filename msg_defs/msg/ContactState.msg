# Wheel-rail contact for every Newmark step taken in one tick (lossless at solver resolution):
# the arrays hold one entry per step, in order, so a recording of these messages reproduces
# the simulation's contact history exactly.
# Sign convention (rail_mem_sim): indentation = wheelset displacement - rail deflection at
# r = 0 + irregularity height; indentation > 0 is compression. Displacements are positive
# downward, the irregularity height positive upward. Contact force >= 0 is compressive for the
# Hertz law; the linearised law may give a (non-physical) negative, tensile force.

std_msgs/Header header          # stamp: simulation clock at the last step of the tick
uint32 run_id                   # increments at every reset
uint64 first_step               # index (from the start of the run) of the first entry
float64 static_load             # W [N], static wheel load of this run
float64[] time                  # [s] time of each step since the start of the run
float64[] position              # s [m] contact position of each step
float64[] contact_force         # F_c [N]
float64[] indentation           # [m]
float64[] irregularity          # [m] railhead irregularity height at the contact point
float64[] rail_deflection       # [m] rail deflection at the contact point r = 0, positive downward
bool[] in_contact               # false while the wheel is off the rail (jumping)
float64 max_contact_force       # [N] maximum of contact_force over this tick
uint32 episode_count            # running count of loss-of-contact episodes in this run

# Every wheel, for vehicles with several (the fields above are the leading wheel's). Bags
# recorded before these fields existed have none: read them as one wheel at r = 0.
uint32 wheel_count              # wheels of the vehicle, leading first
float64[] wheel_offsets         # r_i [m] of each wheel in the moving frame (leading 0, others < 0)
float64[] wheel_static_loads    # [N] static load of each wheel
# Per step and wheel, step-major: entry k * wheel_count + i is step k of wheel i.
float64[] wheel_contact_force   # [N]
float64[] wheel_indentation     # [m]
float64[] wheel_irregularity    # [m] railhead height under each wheel (at x = s + r_i)
float64[] wheel_rail_deflection # [m] rail deflection under each wheel, positive downward
bool[] wheel_in_contact         # false while that wheel is off the rail
