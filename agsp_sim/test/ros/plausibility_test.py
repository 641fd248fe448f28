#!/usr/bin/env python3
"""Finite but implausible input and stale stamps: the leg controllers command zero torque, the
aggregator publishes no state, and each names the field and value in a logged error."""
import os
import sys
import time
import unittest

import rospy
import rostest
from agsp_msgs.msg import AntState, LegCommand
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import JointState

sys.path.insert(0, os.path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402

LEGS = 4
NAMES = ['hip_%d' % i for i in range(LEGS)] + ['knee_%d' % i for i in range(LEGS)]


def ant_state(step):
    s = AntState()
    s.header.stamp = rospy.Time.now()
    s.header.frame_id = 'odom'
    s.episode = 5
    s.step = step
    s.legs = LEGS
    s.torso_pose.position.z = 0.55
    s.torso_pose.orientation.w = 1.0
    s.linear_velocity.x = 0.2
    s.hip_position = [0.1, -0.1, 0.2, -0.2]
    s.knee_position = [0.6, -0.6, -0.6, 0.6]
    s.hip_velocity = [0.0] * LEGS
    s.knee_velocity = [0.0] * LEGS
    s.last_action = [0.0] * (2 * LEGS)
    return s


class Plausibility(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.rosout = u.RosoutWatcher()
        cls.commands = u.Collector('/robot/leg_commands', LegCommand, queue_size=10000)
        cls.aggregated = u.Collector('/robot/state', AntState)
        cls.state_pub = rospy.Publisher('/robot/state', AntState, queue_size=10)
        cls.joint_pub = rospy.Publisher('/robot/joint_states', JointState, queue_size=10)
        cls.odom_pub = rospy.Publisher('/robot/odom', Odometry, queue_size=10)
        for p in (cls.state_pub, cls.joint_pub, cls.odom_pub):
            assert u.wait_for_subscribers(p), 'nodelets did not subscribe to %s' % p.name
        rospy.wait_for_service('/robot/leg_3/load_policy', 20.0)  # the policies are loaded
        time.sleep(0.5)

    def answer(self, state, leg=1):
        """Publishes state until leg answers its step (a new connection may drop the first)."""
        for _ in range(20):
            n0 = len(self.commands.snapshot())
            self.state_pub.publish(state)
            got = self.commands.wait_for(
                lambda m: any(c.step == state.step and c.leg_index == leg for c in m[n0:]), 0.5)
            if got:
                return [c for c in got[n0:] if c.step == state.step and c.leg_index == leg][0]
            state.header.stamp = rospy.Time.now()
        return None

    def logged(self, *texts):
        return self.rosout.wait_for(
            lambda m: any(x.level >= Log.ERROR and all(t in x.msg for t in texts) for x in m), 5.0)

    def test_1_leg_controllers_zero_implausible_states(self):
        good = self.answer(ant_state(10))
        self.assertIsNotNone(good, 'leg 1 did not answer a plausible state')
        self.assertGreater(abs(good.hip_effort) + abs(good.knee_effort), 0.0)
        spoilt = {
            'linear_velocity norm 1e+30': lambda s: setattr(s.linear_velocity, 'x', 1e30),
            'quaternion norm 0': lambda s: setattr(s.torso_pose.orientation, 'w', 0.0),
            'quaternion norm 10': lambda s: setattr(s.torso_pose.orientation, 'w', 10.0),
            'knee_velocity[2] 500': lambda s: s.knee_velocity.__setitem__(2, 500.0),
        }
        for k, (text, spoil) in enumerate(spoilt.items()):
            s = ant_state(20 + k)
            spoil(s)
            c = self.answer(s)
            self.assertIsNotNone(c, 'no command for the state with %s' % text)
            self.assertEqual((c.hip_effort, c.knee_effort), (0.0, 0.0), text)
            # Any leg's line: the legs of one process share each log line's 1 s throttle.
            self.assertIsNotNone(self.logged('implausible state', text), text)
            time.sleep(1.1)

    def test_2_leg_controllers_zero_stale_and_future_stamps(self):
        old = ant_state(40)
        old.header.stamp = rospy.Time.now() - rospy.Duration(2.0)  # watchdog_timeout 0.5
        n0 = len(self.commands.snapshot())
        self.state_pub.publish(old)
        got = self.commands.wait_for(lambda m: any(c.step == 40 and c.leg_index == 1 for c in m[n0:]), 5.0)
        self.assertIsNotNone(got, 'no command for the stale state')
        for c in got[n0:]:
            if c.step == 40:
                self.assertEqual((c.hip_effort, c.knee_effort), (0.0, 0.0))
        self.assertIsNotNone(self.logged('rejected state (stamp too old'))
        time.sleep(1.1)  # the same log line's throttle
        future = ant_state(41)
        future.header.stamp = rospy.Time.now() + rospy.Duration(1.0)  # max_stamp_lead 0.1
        n0 = len(self.commands.snapshot())
        self.state_pub.publish(future)
        got = self.commands.wait_for(lambda m: any(c.step == 41 and c.leg_index == 1 for c in m[n0:]), 5.0)
        self.assertIsNotNone(got, 'no command for the future state')
        for c in got[n0:]:
            if c.step == 41:
                self.assertEqual((c.hip_effort, c.knee_effort), (0.0, 0.0))
        self.assertIsNotNone(self.logged('rejected state (stamp in the future'))

    def _odom(self):
        o = Odometry()
        o.header.stamp = rospy.Time.now()
        o.header.frame_id = 'odom'
        o.pose.pose.position.z = 0.55
        o.pose.pose.orientation.w = 1.0
        return o

    def _joints(self, position):
        j = JointState()
        j.header.stamp = rospy.Time.now()
        j.name = NAMES
        j.position = [position] * len(NAMES)
        j.velocity = [0.0] * len(NAMES)
        return j

    def test_3_aggregator_publishes_no_implausible_state(self):
        n0 = len(self.aggregated.snapshot())
        fast = self._odom()
        fast.twist.twist.linear.x = 1e30
        self.odom_pub.publish(fast)
        time.sleep(0.2)
        self.joint_pub.publish(self._joints(0.3))
        self.assertIsNotNone(self.logged('implausible state: linear_velocity norm 1e+30'))
        self.odom_pub.publish(self._odom())
        time.sleep(0.2)
        nan = self._joints(0.3)
        nan.velocity[NAMES.index('knee_2')] = float('nan')
        self.joint_pub.publish(nan)
        self.assertIsNotNone(self.logged("joint 'knee_2' is not finite"))
        time.sleep(0.3)
        own = [s for s in self.aggregated.snapshot()[n0:] if list(s.hip_position) == [0.3] * LEGS]
        self.assertEqual(own, [], 'an implausible input produced an AntState')
        # Still alive: a good input gives a state.
        self.joint_pub.publish(self._joints(0.35))
        got = self.aggregated.wait_for(lambda m: any(list(s.hip_position) == [0.35] * LEGS for s in m[n0:]), 5.0)
        self.assertIsNotNone(got, 'a plausible JointState was not turned into an AntState')


if __name__ == '__main__':
    rospy.init_node('plausibility_test')
    rostest.rosrun('agsp_sim', 'plausibility', Plausibility)
