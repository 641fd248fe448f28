# New weights are on disk: controllers and the predictor reload them off their control thread.
# The learner writes them atomically (temporary file + rename), so a reader never sees a torn file.
std_msgs/Header header          # stamp: wall time of the export
uint32 version                  # increases with every export of this learner
uint64 env_steps                # learner env steps at the export
string policy_dir               # absolute directory with policy.json + policy.pt (+ predictor.pt / kalman.bin, config.yaml)
float64 exploration_noise       # std of the Gaussian noise training-mode controllers add to these weights' actions (the learner's config key exploration_noise)
