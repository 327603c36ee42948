# The paper's Table 3 (uniform track): every case of config/table3.yaml, amplitudes x speeds,
# each run from the steady state to its end, exactly as rail-mem-study table3 runs it.
name: table3
description: Ang et al. (2014) Table 3 grid, amplitudes x speeds on a uniform foundation
grid: table3
