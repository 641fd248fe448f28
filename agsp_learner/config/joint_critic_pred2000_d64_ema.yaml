# An issue-4 experiment: joint_critic_pred2000_d64.yaml with the predictor's weights averaged
# (Polyak, decay 0.999 per update, AgspConfig::ema): the modules' observations and the export
# carry the average, the optimizer trains the raw weights. Offline, on a fixed decentralized ant4
# gait with the trainer's batch 64 and lr 1e-3 (8000 updates, deterministic held-out episodes),
# the average raises "within 30%" from 50.8% to 54.8% (results/predictor_study/*_ema*.json).
critic: joint
predictor_updates: 2000
agsp_d_model: 64
agsp_ema: 0.999
