#!/usr/bin/env python3
"""The sim reports on /diagnostics: steps, zero-torque (timed-out) leg commands, rejected commands."""
import os
import sys
import threading
import unittest

import rospy
import rostest
from agsp_msgs.msg import AntState, LegCommand
from diagnostic_msgs.msg import DiagnosticArray

sys.path.insert(0, os.path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402

LEGS = 4
NAME = '/env0/sim'


class Legs(object):
    """Answers every AntState with one command per leg in `answering` (a fixed small torque)."""

    def __init__(self):
        self.answering = set(range(LEGS))
        self.lock = threading.Lock()
        self.pub = rospy.Publisher('/env0/leg_commands', LegCommand, queue_size=100, tcp_nodelay=True)
        self.sub = rospy.Subscriber('/env0/state', AntState, self._cb, queue_size=10, tcp_nodelay=True)

    def _cb(self, s):
        with self.lock:
            legs = sorted(self.answering)
        for i in legs:
            c = LegCommand()
            c.header.stamp = s.header.stamp
            c.leg_index = i
            c.episode = s.episode
            c.step = s.step
            c.hip_effort = 0.1
            c.knee_effort = -0.1
            self.pub.publish(c)

    def answer(self, legs):
        with self.lock:
            self.answering = set(legs)


class SimDiagnostics(unittest.TestCase):
    def test_counts_zero_torque_and_rejected_commands(self):
        diag = u.Collector('/diagnostics', DiagnosticArray)
        legs = Legs()
        self.assertTrue(u.wait_for_subscribers(legs.pub), 'the sim did not subscribe to leg_commands')

        def status_after(pred):
            d = u.next_sim_status(diag, NAME, pred)
            self.assertIsNotNone(d, 'no matching /diagnostics status from %s' % NAME)
            return d

        # Every leg answers: the sim steps, nothing is counted, level OK.
        ok = status_after(lambda d: int(d['steps']) >= 50)
        self.assertEqual(ok['mode'], 'lockstep')
        self.assertEqual(int(ok['legs']), LEGS)
        self.assertEqual(int(ok['zero_torque_commands']), 0, ok)
        self.assertEqual(ok['level'], 0, ok['message'])

        # Leg 3 goes silent: each step waits out the 0.1 s timeout and counts one zero-torque
        # command for it; the status turns WARN.
        legs.answer([0, 1, 2])
        first = status_after(lambda d: int(d['zero_torque_commands']) >= 1)
        warn = status_after(lambda d: int(d['zero_torque_commands']) >= int(first['zero_torque_commands']) + 5)
        self.assertEqual(warn['level'], 1, warn['message'])
        self.assertIn('zero torque', warn['message'])
        # Between two reports with leg 3 silent, every step is one zero-torque command (the
        # counters of a report are read together, under the sim's lock).
        self.assertEqual(int(warn['zero_torque_commands']) - int(first['zero_torque_commands']),
                         int(warn['steps']) - int(first['steps']), (first, warn))
        self.assertEqual(int(warn['zero_torque_commands']), int(warn['zero_torque_steps']), warn)

        # Back to all legs, then a non-finite command and one for a leg the sim does not have.
        legs.answer(range(LEGS))
        bad = LegCommand(leg_index=0, step=0, hip_effort=float('nan'), knee_effort=0.0)
        legs.pub.publish(bad)
        legs.pub.publish(LegCommand(leg_index=LEGS + 3, step=0, hip_effort=0.0, knee_effort=0.0))
        rej = status_after(lambda d: int(d['rejected_commands']) >= 2)
        self.assertEqual(int(rej['rejected_commands']), 2, rej)
        # With every leg answering again the counter stops growing and the status is OK again.
        z = int(rej['zero_torque_commands'])
        calm = status_after(lambda d: d['level'] == 0 and int(d['steps']) > int(rej['steps']) + 20)
        later = status_after(lambda d: int(d['steps']) > int(calm['steps']))
        self.assertEqual(int(later['zero_torque_commands']), int(calm['zero_torque_commands']), later)
        self.assertLessEqual(int(calm['zero_torque_commands']) - z, 1, calm)


if __name__ == '__main__':
    rospy.init_node('sim_diagnostics_test')
    rostest.rosrun('agsp_sim', 'sim_diagnostics', SimDiagnostics)
