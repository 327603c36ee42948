# Published (transient-local, so late subscribers and recorders get it) whenever a run starts:
# at start-up, after every reset, and when a run-time parameter change takes effect.
# parameter_names/parameter_values hold every model parameter (dotted schema names) with its
# value as YAML text, so a recording carries the full configuration of every run.

std_msgs/Header header          # stamp: simulation time at which this configuration applies
uint32 run_id                   # increments at every reset
uint32 revision                 # increments at every run-time parameter change within a run
string reason                   # "start", "reset" or "parameter change"
float64 static_load             # W [N]
float64 speed                   # [m/s] requested speed
float64 stiffness_ratio         # n = k2 / k1
float64 transition_position     # x0 [m]
float64 irregularity_amplitude  # a [m]
float64 irregularity_wavelength # lambda [m]
string contact_model            # "hertz" or "linear"
string[] parameter_names
string[] parameter_values
