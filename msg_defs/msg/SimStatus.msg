# Simulation status, published every tick.

uint8 PHASE_NONE=0              # no stiffness transition (stiffness ratio 1)
uint8 PHASE_AHEAD=1             # transition point x0 ahead of the mesh: all elements k1
uint8 PHASE_INSIDE=2            # x0 inside the mesh: piecewise foundation
uint8 PHASE_BEHIND=3            # x0 behind the mesh: all elements k2

std_msgs/Header header          # stamp: simulation time
uint32 run_id
float64 sim_time                # [s] simulation time since the start of the run
float64 distance                # [m] distance travelled by the contact point
float64 target_distance         # [m] solver.distance at which the run ends; 0: endless (never finished)
uint64 step_count               # Newmark steps taken in this run
float64 real_time_factor        # achieved (simulated seconds per wall-clock second, last second)
float64 requested_real_time_factor  # 0 means as fast as possible
bool behind                     # the achieved factor fell more than 10 % short of the requested one
uint8 transition_phase
bool paused
bool finished
string last_error               # empty when all is well
