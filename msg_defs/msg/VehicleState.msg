# State of the moving sprung-mass vehicle (the shares bearing on one wheel) at the end of a tick.
# Sign convention (rail_mem_sim): vertical displacements, velocities and accelerations are
# positive DOWNWARD, measured from the unloaded position.

std_msgs/Header header            # stamp: simulation time
uint32 run_id
float64 contact_position          # s [m], distance travelled by the contact point
float64 speed                     # v [m/s]
float64 acceleration              # dv/dt [m/s^2] (non-zero while a speed change ramps)
float64 target_speed              # [m/s] speed the ramp is heading for
float64 car_body_displacement     # [m]
float64 car_body_velocity         # [m/s]
float64 car_body_acceleration     # [m/s^2]
float64 bogie_displacement        # [m]
float64 bogie_velocity            # [m/s]
float64 bogie_acceleration        # [m/s^2]
float64 wheelset_displacement     # [m]
float64 wheelset_velocity         # [m/s]
float64 wheelset_acceleration     # [m/s^2]
