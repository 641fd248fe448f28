# An issue-4 experiment for ant8: joint_critic_pred2000.yaml (4x the thesis's predictor updates,
# width 32) with the predictor's weights averaged (Polyak, decay 0.999 per update,
# AgspConfig::ema). The width-64 variant (joint_critic_pred2000_d64_ema.yaml, ant4's best) would
# cost ~3x the predictor updates' time; at width 32 the 2000 updates per 5000 learning steps add
# ~15 min to a 500k-step ant8 training on this machine.
critic: joint
predictor_updates: 2000
agsp_ema: 0.999
