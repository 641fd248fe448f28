#!/usr/bin/env python3
"""Sim + N leg nodelets in lock-step: K steps, every leg answers every step, the torso moves."""
import collections
import sys
import unittest

import rospy
import rostest
from agsp_msgs.msg import AntState, LegCommand

sys.path.insert(0, __import__('os').path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402


class ClosedLoop(unittest.TestCase):
    def test_lockstep_loop_moves_the_torso(self):
        legs = rospy.get_param('~legs')
        steps = rospy.get_param('~steps', 150)
        states = u.Collector('/env0/state', AntState)
        commands = u.Collector('/env0/leg_commands', LegCommand, queue_size=10000)
        got = states.wait_for(lambda m: any(s.step >= steps for s in m), timeout=90.0)
        self.assertIsNotNone(got, 'the lock-step sim did not reach %d steps' % steps)
        first = [s for s in got if s.episode == got[-1].episode][0]
        last = got[-1]
        self.assertEqual(last.legs, legs)
        self.assertGreater(u.horizontal_distance(first, last), 0.02, 'the torso did not move')
        # Every leg answered every step the sim took (no zero-torque timeouts).
        by_step = collections.defaultdict(set)
        for c in commands.snapshot():
            if c.step < steps:
                by_step[c.step].add(c.leg_index)
        complete = [k for k in range(1, steps) if by_step[k] == set(range(legs))]
        self.assertGreaterEqual(len(complete), steps - 2, 'steps without all %d commands' % legs)
        efforts = [abs(c.hip_effort) + abs(c.knee_effort) for c in commands.snapshot()]
        self.assertGreater(max(efforts), 0.05, 'the policy commanded zero torque')
        self.assertLessEqual(max(abs(c.hip_effort) for c in commands.snapshot()), 1.0)


if __name__ == '__main__':
    rospy.init_node('closed_loop_test')
    rostest.rosrun('agsp_sim', 'closed_loop', ClosedLoop)
