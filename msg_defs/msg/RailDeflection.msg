# Rail deflection along the moving element mesh at the end of one simulation tick.
# Sign convention (rail_mem_sim): vertical displacements are positive DOWNWARD.
# The mesh moves with the wheel: node i sits at r = r_start + i * node_spacing, where
# r = x - s is the moving coordinate and s the distance travelled by the contact point.

std_msgs/Header header        # stamp: simulation time
uint32 run_id                 # increments at every reset
float64 contact_position      # s [m], distance travelled by the contact point
float64 r_start               # [m] moving coordinate of node 0 (rear end of the mesh)
float64 node_spacing          # [m] element length
float64[] deflection          # [m] rail deflection at each node, positive downward
float64 contact_deflection    # [m] rail deflection at the contact point r = 0
float64 transition_r          # [m] r0 = x0 - s of the stiffness transition (NaN if none)
