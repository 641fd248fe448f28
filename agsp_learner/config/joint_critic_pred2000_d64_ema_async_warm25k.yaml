# An issue-4 experiment for ant4's standing seeds: ant4's best cell recipe
# (joint_critic_pred2000_d64_ema.yaml) with the predictor trained in a second thread
# (predictor_async) and 25000 uniform-random warm-up steps instead of 10000 (the later default of
# the TD3 authors' reference code). Seed 0 never leaves the standing start with 10000 warm-up
# steps under baseline-joint, agsp-joint and agsp-joint-pred2000-d64-ema alike.
critic: joint
predictor_updates: 2000
agsp_d_model: 64
agsp_ema: 0.999
predictor_async: true
warmup_steps: 25000
