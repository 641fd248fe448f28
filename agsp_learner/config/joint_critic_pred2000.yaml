# An issue-4 experiment: the joint module critic (joint_critic.yaml) with 4x the thesis's
# predictor updates (2000 instead of 500 every 5000 learning steps), to test whether AGSP's
# in-training accuracy (within 30%) is limited by the number of predictor updates. CPU overhead
# over the baseline +45% (docs/benchmarks.md; the thesis's 500: +9.5-14.6%).
critic: joint
predictor_updates: 2000
