# An issue-4 experiment for ant8's standing seed: the warm-up-25k recipe
# (joint_critic_pred2000_d64_ema_async_warm25k.yaml) with the actor's pre-tanh outputs penalized
# (actor_preact_l2). ant8 seed 1 of that recipe stands from ~30k steps with every action at the
# bound (control cost 0.92 of its maximum 1.0 per step), where tanh's gradient is zero in float:
# the actor cannot follow its critic any more. The term's gradient does not vanish there.
# 0.1 kept the actions small and 0.01 walked but fell (final failure 1.00, best 0.70); session 25
# tries the next value down, trained to 450k so its last 50k steps can refine the predictor.
critic: joint
predictor_updates: 2000
agsp_d_model: 64
agsp_ema: 0.999
predictor_async: true
warmup_steps: 25000
actor_preact_l2: 0.001
