# Joint names of the robot in the suite's leg order (leg 0 front-left at 45 deg, clockwise),
# and +1/-1 per leg to turn the robot's knee sign into the model's. Edit for your hardware.
hip_joints: [hip_0, hip_1, hip_2, hip_3, hip_4, hip_5]
knee_joints: [knee_0, knee_1, knee_2, knee_3, knee_4, knee_5]
knee_sign_flip: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
