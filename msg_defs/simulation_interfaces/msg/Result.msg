# Outcome of a simulation_interfaces call: a code and, when it helps, a text for people.
# Codes above 100 are specific to one service and declared in its own definition.

uint8 RESULT_FEATURE_UNSUPPORTED = 0   # this simulator does not do that (see GetSimulatorFeatures)
uint8 RESULT_OK = 1
uint8 RESULT_NOT_FOUND = 2             # the request names something that does not exist
uint8 RESULT_INCORRECT_STATE = 3       # not now: the simulation is in the wrong state for it
uint8 RESULT_OPERATION_FAILED = 4      # supported and well formed, but it did not succeed

uint8 result
string error_message
