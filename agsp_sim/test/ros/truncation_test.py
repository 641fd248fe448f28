#!/usr/bin/env python3
"""A truncated transition waits for the prediction of its last state (lock-step, agsp)."""
import os
import sys
import unittest

import rospy
import rostest
from agsp_msgs.msg import AntState, LegCommand, PredictedDv, Transition

sys.path.insert(0, os.path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402

LEGS = 4
STEPS = 20  # the launch file's ~max_episode_steps


def fake_dv(step):
    """The fake predictor's answer to a state: tells which state it answered."""
    return (0.01 * step, -0.5, 0.25)


class Truncation(unittest.TestCase):
    def test_truncated_transition_carries_the_last_states_prediction(self):
        transitions = u.Collector('/env1/transitions', Transition, queue_size=10000)
        cmd_pub = rospy.Publisher('/env1/leg_commands', LegCommand, queue_size=100, tcp_nodelay=True)
        dv_pub = rospy.Publisher('/env1/predicted_dv', PredictedDv, queue_size=100, tcp_nodelay=True)

        stamps = []

        def on_state(s):
            stamps.append((s.episode, s.step, s.header.stamp.to_sec()))
            d = PredictedDv()
            d.header = s.header
            d.episode = s.episode
            d.step = s.step
            d.valid = True
            d.dv.x, d.dv.y, d.dv.z = fake_dv(s.step)
            dv_pub.publish(d)
            for i in range(LEGS):
                c = LegCommand(leg_index=i, episode=s.episode, step=s.step, hip_effort=0.1, knee_effort=-0.1)
                c.header.stamp = s.header.stamp
                cmd_pub.publish(c)

        rospy.Subscriber('/env1/state', AntState, on_state, queue_size=100, tcp_nodelay=True)
        self.assertTrue(u.wait_for_subscribers(cmd_pub) and u.wait_for_subscribers(dv_pub))
        got = transitions.wait_for(lambda m: sum(1 for t in m if t.truncated) >= 2, 30.0)
        self.assertIsNotNone(got, 'fewer than 2 truncated episodes')
        truncated = [t for t in got if t.truncated]
        for t in truncated:
            self.assertEqual(t.next_state.step, STEPS)
            self.assertFalse(t.terminated)
            self.assertEqual(tuple(round(x, 6) for x in t.next_predicted_dv), fake_dv(STEPS),
                             'a truncated transition must carry the prediction of its last state')
        # Every other transition carries its next state's prediction too, and the next episode
        # starts at step 0 after the last state's wait.
        for t in got:
            if not t.truncated and not t.terminated:
                self.assertEqual(tuple(round(x, 6) for x in t.next_predicted_dv), fake_dv(t.next_state.step))
        after = [t for t in got if t.state.episode == truncated[0].state.episode + 1]
        self.assertTrue(after and after[0].state.step == 0, 'the next episode did not start at step 0')
        # The last state of a truncated episode and the next episode's first state are both
        # published without a step between them: their stamps must still differ (tf2 drops a
        # repeated stamp), so every AntState stamp increases. (The sim re-sends the open state,
        # same stamp, while the controllers have not answered yet at start-up: one per state.)
        seen = []
        for x in list(stamps):
            if not seen or x[:2] != seen[-1][:2]:
                seen.append(x)
        self.assertGreater(len({e for e, _, _ in seen}), 1)
        repeats = [(a, b) for a, b in zip(seen, seen[1:]) if b[2] <= a[2]]
        self.assertEqual(repeats, [], 'AntState stamps that do not increase')


if __name__ == '__main__':
    rospy.init_node('truncation_test')
    rostest.rosrun('agsp_sim', 'truncation', Truncation)
