# agsp_train's defaults (the thesis's TD3 settings); copy and edit, pass with --config FILE.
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
actor_preact_l2: 0         # actor loss + this * sum z^2, z = pre-tanh output (0: plain TD3)
exploration_noise: 0.1
warmup_steps: 10000
updates_per_step: 1
replay_capacity: 1000000
eval_interval: 10000
eval_episodes: 5
checkpoint_interval: 50000
success_threshold: 1500
