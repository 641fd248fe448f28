# An issue-4 experiment: ant4's warm-up-25k recipe (joint_critic_pred2000_d64_ema_async_warm25k)
# with every predictor token carrying its step's provisional action (the actor's noise-free
# action with the previous step's prediction; PredictorFeed, agsp_provisional_action).
critic: joint
predictor_updates: 2000
agsp_d_model: 64
agsp_ema: 0.999
predictor_async: true
warmup_steps: 25000
agsp_provisional_action: true
