# An issue-4 experiment: joint_critic_pred2000_d64.yaml with the predictor trained on the last
# 50k (window, dV) pairs instead of 200k. Inside the d64 trainings the predictor's accuracy on
# the (deterministic) evaluation episodes still rises at 300k steps (prediction.csv), and offline
# the same predictor reaches 47-52% within 30% on noise-free held-out episodes of a fixed
# decentralized gait (results/predictor_study/*_test_noise0.json): the gap looks like the
# predictor lagging a moving policy. A shorter buffer keeps its data closer to the current one.
critic: joint
predictor_updates: 2000
agsp_d_model: 64
predictor_buffer: 50000
