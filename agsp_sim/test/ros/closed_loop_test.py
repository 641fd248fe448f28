#!/usr/bin/env python3
"""Sim + N leg nodelets in lock-step: K steps, every leg answers every step, the torso moves."""
import sys
import unittest

import rospy
import rostest
from agsp_msgs.msg import AntState, LegCommand
from diagnostic_msgs.msg import DiagnosticArray

sys.path.insert(0, __import__('os').path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402


class ClosedLoop(unittest.TestCase):
    def test_lockstep_loop_moves_the_torso(self):
        legs = rospy.get_param('~legs')
        steps = rospy.get_param('~steps', 150)
        states = u.Collector('/env0/state', AntState)
        commands = u.Collector('/env0/leg_commands', LegCommand, queue_size=10000)
        diagnostics = u.Collector('/diagnostics', DiagnosticArray)
        # Judge a whole episode that starts after both subscriptions are live (the lock-step sim
        # runs as fast as its controllers answer, so early messages may be missed).
        self.assertIsNotNone(commands.wait_for(lambda m: len(m) > 0, 60.0), 'no LegCommand at all')
        start = len(states.snapshot())

        got = states.wait_for(lambda m: u.episode_reaching(m, steps, start) is not None,
                              timeout=90.0)
        self.assertIsNotNone(got, 'no episode reached %d lock-step steps' % steps)
        ep = u.episode_reaching(got, steps, start)
        first, last = ep[0], [x for x in ep if x.step >= steps][0]
        self.assertEqual(last.legs, legs)
        self.assertGreater(u.horizontal_distance(first, last), 0.02, 'the torso did not move')
        # Every leg answered every step (no zero-torque timeouts), judged by the sim itself: its
        # /diagnostics counters cover every step since the start, and the first status that arrives
        # after the judged episode covers that episode. (A rospy collector may drop messages under
        # load, so the commands it saw are not the evidence.)
        d = u.next_sim_status(diagnostics, '/env0/sim', timeout=10.0)
        self.assertIsNotNone(d, 'no /diagnostics status from /env0/sim')
        self.assertGreaterEqual(int(d['steps']), steps, d)
        self.assertEqual(d['mode'], 'lockstep')
        self.assertEqual(int(d['legs']), legs)
        self.assertEqual(int(d['zero_torque_commands']), 0, 'leg commands timed out: %s' % d)
        self.assertEqual(int(d['rejected_commands']), 0, d)
        self.assertEqual(d['level'], 0, d['message'])
        self.assertEqual({c.leg_index for c in commands.snapshot()}, set(range(legs)))
        efforts = [abs(c.hip_effort) + abs(c.knee_effort) for c in commands.snapshot()]
        self.assertGreater(max(efforts), 0.05, 'the policy commanded zero torque')
        self.assertLessEqual(max(abs(c.hip_effort) for c in commands.snapshot()), 1.0)


if __name__ == '__main__':
    rospy.init_node('closed_loop_test')
    rostest.rosrun('agsp_sim', 'closed_loop', ClosedLoop)
