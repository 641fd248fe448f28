#!/usr/bin/env python3
"""Under /use_sim_time the controllers' stamp check accepts a lock-step sim's states."""
import os
import sys
import unittest

import rospy
import rostest
from agsp_msgs.msg import AntState, LegCommand
from rosgraph_msgs.msg import Log

sys.path.insert(0, os.path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402

STEPS = 100


class SimTimeStamps(unittest.TestCase):
    def test_no_state_is_rejected_for_its_stamp(self):
        self.assertTrue(rospy.get_param('/use_sim_time'))
        rosout = u.RosoutWatcher()
        states = u.Collector('/env0/state', AntState)
        commands = u.Collector('/env0/leg_commands', LegCommand, queue_size=10000)
        self.assertIsNotNone(commands.wait_for(lambda m: len(m) > 0, 60.0), 'no LegCommand at all')
        start = len(states.snapshot())
        got = states.wait_for(lambda m: len(m) - start >= STEPS, 90.0)
        self.assertIsNotNone(got, 'the lock-step loop did not run %d steps' % STEPS)
        # Sim time: the states' stamps are on the /clock, far below any wall-clock time.
        self.assertLess(got[-1].header.stamp.to_sec(), 1e6)
        rejected = [x.msg for x in rosout.snapshot() if x.level >= Log.ERROR and 'rejected state' in x.msg]
        self.assertEqual(rejected, [])
        answered = [c for c in commands.snapshot() if c.step != LegCommand.NO_STATE]
        self.assertEqual({c.leg_index for c in answered}, set(range(4)))
        self.assertGreater(max(abs(c.hip_effort) + abs(c.knee_effort) for c in answered), 0.05,
                           'the policy commanded zero torque')


if __name__ == '__main__':
    rospy.init_node('sim_time_stamps_test')
    rostest.rosrun('agsp_sim', 'sim_time_stamps', SimTimeStamps)
