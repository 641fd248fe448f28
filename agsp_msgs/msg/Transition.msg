# One control step of one simulator, everything the learner needs to rebuild every module's
# observation and the predictor's training pair. Published by the sim once the commands of the
# next step are known (so next_predicted_dv is what the modules saw there).
std_msgs/Header header          # stamp: sim time of next_state
uint16 env_id                   # which sim (several sims may feed one learner)
uint64 seq                      # transitions published by this sim since it started (acknowledged by the learner)
AntState state                  # state at which the action was taken
float64[] action                # normalized env actions applied (2N: hip_0, knee_0, ...), in [-1, 1]
float64[3] predicted_dv         # AGSP prediction the modules saw at state, world frame [m/s]; zeros if none
AntState next_state             # state after the step (the terminal state when terminated or truncated)
float64[3] next_predicted_dv    # prediction at next_state [m/s]; zeros after a terminal step (and after a truncated one in free mode)
float64[3] true_dv              # next_state.linear_velocity - state.linear_velocity [m/s], world frame
float64 reward                  # forward + healthy - ctrl - contact (gym Ant-v2)
float64 forward                 # forward reward: torso dx / dt [m/s]
float64 healthy                 # healthy reward
float64 ctrl                    # control cost (subtracted)
float64 contact                 # contact cost (subtracted)
bool terminated                 # unhealthy: episode ended, no bootstrapping
bool truncated                  # time limit reached: episode ended, bootstrapped
bool non_finite                 # MuJoCo diverged on this step (terminated; next_state is no sample of the dynamics)
