# An issue-4 experiment: joint_critic_pred2000_d64.yaml (4x the thesis's predictor updates, width
# 64) with the thesis's normalized error as the supervised loss (agsp_loss: normalized) instead of
# the MSE: the metric "within 30%" counts every step alike, the MSE weighs the large changes.
critic: joint
predictor_updates: 2000
agsp_d_model: 64
agsp_loss: normalized
