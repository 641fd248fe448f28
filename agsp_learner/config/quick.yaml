# A short configuration for trying the pipeline out (scripts/run_experiments --quick).
warmup_steps: 2000
eval_interval: 5000
eval_episodes: 2
checkpoint_interval: 10000
replay_capacity: 200000
