# The paper's Table 5 (stiffness transition at 90 m/s): every case of config/table5.yaml, each
# run from the steady state to its end, with exactly the configuration rail-mem-study table5 uses.
name: table5
description: Ang et al. (2014) Table 5 grid, amplitudes x stiffness ratios at 90 m/s
grid: table5
