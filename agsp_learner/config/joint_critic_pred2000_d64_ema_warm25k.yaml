# An issue-4 experiment: joint_critic_pred2000_d64_ema_async_warm25k.yaml with the predictor
# trained synchronously again (no predictor_async). It separates the two changes that config made
# together: the 25000-step warm-up (every ant4 seed walked with it) and the async predictor's lag
# (the walking seeds of the 10000-step sync cell lost accuracy with both: 57.0 -> 47.5%,
# 38.6 -> 31.8% within 30%).
critic: joint
predictor_updates: 2000
agsp_d_model: 64
agsp_ema: 0.999
warmup_steps: 25000
