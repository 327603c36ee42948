# Run state of a simulation, as read by GetSimulationState and requested by SetSimulationState.

uint8 STATE_STOPPED = 0    # not running and back at the start (paused and fully reset)
uint8 STATE_PLAYING = 1    # time advances
uint8 STATE_PAUSED = 2     # time holds; stepping on request
uint8 STATE_QUITTING = 3   # the simulator is closing down

uint8 state
