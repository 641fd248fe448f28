# An issue-4 experiment for ant8: ant4's best recipe (joint_critic_pred2000_d64_ema.yaml: 2000
# predictor updates per 5000 learning steps, width 64, averaged weights) with the predictor
# trained in a second thread (predictor_async), so the width-64 schedule, ~3x the width-32
# predictor time, overlaps the policy updates on a second core instead of adding to them.
# Against joint_critic_pred2000_ema.yaml (width 32) only the width changes (and the one-interval
# lag of the asynchronous hand-over).
critic: joint
predictor_updates: 2000
agsp_d_model: 64
agsp_ema: 0.999
predictor_async: true
