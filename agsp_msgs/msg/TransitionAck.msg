# The learner has consumed (stored and learned from) transition `seq` of sim `env_id`.
# A lock-step sim with learner_lag L does not step while more than L of its transitions are unacknowledged.
uint16 env_id
uint64 seq
