# Progress of the learner node (rostopic echo -p gives a plottable CSV).
std_msgs/Header header          # stamp: wall time of the report
uint64 env_steps                # transitions learned from (all sims together)
uint64 episodes                 # finished episodes
float64 last_return             # return of the last finished episode
float64 last_eval_return        # mean return of the last in-process evaluation (NaN before the first)
float64 critic_loss             # TD3 critic loss (squared TD error of both critics), moving average over ~100 updates
float64 actor_loss              # last TD3 actor loss (-Q), NaN before the first actor update
float64 predictor_loss          # last AGSP training loss (NaN for methods without a predictor)
float64 updates_per_s           # TD3 updates per wall second since the node started
float64 env_steps_per_s         # transitions per wall second since the node started
uint32 policy_version           # version of the last PolicyUpdate published
