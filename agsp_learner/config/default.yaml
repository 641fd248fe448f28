# agsp_train's defaults (the thesis's TD3 settings with the joint module critic); copy and edit,
# pass with --config FILE. Every key: agsp_train --config-keys.
ctrl_cost_mode: thesis      # thesis (0.5*sum(a^2), /N for N > 4) | sum | per_leg
max_episode_steps: 1000
hidden: [256, 256]
actor_lr: 1.0e-3
critic_lr: 2.0e-3
batch: 200
gamma: 0.99
tau: 0.005
policy_noise: 0.2
noise_clip: 0.5
policy_delay: 2
exploration_noise: 0.1
warmup_steps: 10000
updates_per_step: 1
replay_capacity: 1000000
critic: joint               # module critic: joint (sees every leg's action) | local (thesis)
eval_interval: 10000
eval_episodes: 5
checkpoint_interval: 50000
success_threshold: 1500
