# The suite's 6-leg ant: leg mount angles [deg] (leg order: leg 0 front-left, clockwise) and
# knee signs, as agsp_env --legs 6 --info prints them (test_ant_model checks this file).
# Leg controllers with these (~leg_angles_deg, ~knee_sign) run a local-view policy on this
# body whatever body it was trained on. Edit for your hardware.
leg_angles_deg: [30, -30, -90, -150, 150, 90]
knee_sign: [1, 1, 1, -1, -1, 1]
