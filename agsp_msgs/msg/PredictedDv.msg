# AGSP prediction of the torso's change of linear velocity over the next control step,
# published by the predictor once per AntState (same stamp, episode and step).
std_msgs/Header header          # stamp and frame of the AntState it answers; frame_id "odom"
uint32 episode                  # episode of that AntState
uint32 step                     # step of that AntState
bool valid                      # false until the predictor has trained weights (dv is zero then)
geometry_msgs/Vector3 dv        # predicted v(step+1) - v(step) in the world frame [m/s], each in [-3, 3]
