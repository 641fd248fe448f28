#!/usr/bin/env python3
"""A disabled leg: from step 20 its applied torque is zero while the other legs act, nothing
waits for it (no command timeouts) and nothing counts it as a missing or rejected command."""
import sys
import unittest

import rospy
import rostest
from agsp_msgs.msg import AntState
from diagnostic_msgs.msg import DiagnosticArray

sys.path.insert(0, __import__('os').path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402

DISABLED, FROM, STEPS = 1, 20, 80


class DisabledLeg(unittest.TestCase):
    def test_the_disabled_leg_gives_no_torque_and_the_sim_does_not_wait(self):
        states = u.Collector('/env0/state', AntState)
        diagnostics = u.Collector('/diagnostics', DiagnosticArray)

        # 5 s per step if the sim waited for the dead leg: 80 steps would take minutes.
        got = states.wait_for(lambda m: u.episode_reaching(m, STEPS) is not None, timeout=60.0)
        self.assertIsNotNone(got, 'no episode reached %d steps' % STEPS)
        ep = u.episode_reaching(got, STEPS)
        # A state's last_action is the action of the step into it: step s + 1 shows step s's.
        before = [x for x in ep if 1 <= x.step <= FROM]
        after = [x for x in ep if FROM < x.step <= STEPS]
        self.assertTrue(before and after)
        leg = lambda x, i: x.last_action[2 * i:2 * i + 2]  # noqa: E731
        self.assertTrue(any(max(abs(v) for v in leg(x, DISABLED)) > 0 for x in before),
                        'the leg did not act before it failed')
        for x in after:
            self.assertEqual(list(leg(x, DISABLED)), [0.0, 0.0], 'step %d' % x.step)
        for i in (0, 2, 3):
            self.assertTrue(any(max(abs(v) for v in leg(x, i)) > 0 for x in after), i)
        d = u.next_sim_status(diagnostics, '/env0/sim', timeout=10.0)
        self.assertIsNotNone(d, 'no /diagnostics status from /env0/sim')
        self.assertEqual(int(d['zero_torque_commands']), 0, d)
        self.assertEqual(int(d['rejected_commands']), 0, d)


if __name__ == '__main__':
    rospy.init_node('disabled_leg_test')
    rostest.rosrun('agsp_sim', 'disabled_leg', DisabledLeg)
