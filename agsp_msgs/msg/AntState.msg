# Full state of an N-leg ant at one control step (published by the sim or by
# the hardware state aggregator). Legs are in the suite's leg order
# (leg 0 front-left at 45 deg, indices increase clockwise seen from above).
std_msgs/Header header          # stamp: sim (or hardware) time; frame_id: world frame ("odom")
uint32 episode                  # episode index since the node started
uint32 step                     # control step within the episode (0 right after reset)
uint16 legs                     # number of legs N
geometry_msgs/Pose torso_pose   # torso pose in the world frame [m], orientation as quaternion
geometry_msgs/Vector3 linear_velocity   # torso linear velocity in the world frame [m/s]
geometry_msgs/Vector3 angular_velocity  # torso angular velocity in the torso frame [rad/s]
float64[] hip_position          # [rad], N values, MuJoCo joint sign (hip_<i>)
float64[] knee_position         # [rad], N values, MuJoCo joint sign (knee_<i>)
float64[] hip_velocity          # [rad/s], N values
float64[] knee_velocity         # [rad/s], N values
float64[] foot_force            # [N] norm of the external force on each leg's shin body, N values
float64[] last_action           # normalized env actions (2N: hip_0, knee_0, hip_1, ...) applied in the step
                                # that led to this state, MuJoCo joint sign; zeros right after a reset
