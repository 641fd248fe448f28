# Normalized torque command of one leg module for one control step.
std_msgs/Header header   # stamp: time of the AntState this command answers
uint16 leg_index         # leg 0..N-1 in the suite's leg order
uint32 episode           # episode of the AntState this command answers (tells a reset's step 0 apart)
uint32 step              # step index of the AntState this command answers (NO_STATE: none)
uint32 NO_STATE = 4294967295  # step of a watchdog's zero-torque command: it answers no state
float64 hip_effort       # normalized hip torque in [-1, 1] (x gear 150 in the sim)
float64 knee_effort      # normalized knee torque in [-1, 1], MuJoCo joint sign (a robot's own
                         # sign: StateAggregatorNodelet's joint_commands, knee x ~knee_sign_flip)
