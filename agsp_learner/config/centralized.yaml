# The centralized baseline: one TD3 agent sees the whole body (11 + 4N) and outputs all 2N
# torques (the same TD3 settings as the modules).
method: centralized
