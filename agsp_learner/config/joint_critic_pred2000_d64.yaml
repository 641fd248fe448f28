# An issue-4 experiment: joint_critic_pred2000.yaml with a predictor twice as wide (width 64
# instead of 32; 8 heads of 8). The offline study on a decentralized ant4 gait gained ~5 points
# of held-out "within 30%" from the width (results/predictor_study/*_2k_d64.json); this tests it
# inside a training. CPU overhead over the baseline +77% (docs/benchmarks.md; goal +20%): a
# test of the accuracy ceiling, not a default.
critic: joint
predictor_updates: 2000
agsp_d_model: 64
