# An issue-4 experiment: the ant8 recipe joint_critic_pred2000_d64_ema_async_warm25k.yaml with
# every env step also stored as its left-right mirror image (mirror: the mirrored transitions of
# all modules in the replay buffer, the mirrored (window, dV) pairs in the predictor's buffer;
# twice the data for the critic, the actor and the predictor, no env step more).
critic: joint
predictor_updates: 2000
agsp_d_model: 64
agsp_ema: 0.999
predictor_async: true
warmup_steps: 25000
mirror: true
