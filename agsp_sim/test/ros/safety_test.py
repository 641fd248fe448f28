#!/usr/bin/env python3
"""Controller safety: watchdog -> zero torque; bad input rejected with a logged error; bad policies refused."""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

import rospy
import rostest
from agsp_msgs.msg import AntState, LegCommand, PredictedDv
from agsp_msgs.srv import LoadPolicy
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import JointState

sys.path.insert(0, os.path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402

LEGS = 4


def ant_state(step, nan=False):
    s = AntState()
    s.header.stamp = rospy.Time.now()
    s.header.frame_id = 'odom'
    s.episode = 3
    s.step = step
    s.legs = LEGS
    s.torso_pose.position.z = 0.55
    s.torso_pose.orientation.w = 1.0
    s.linear_velocity.x = 0.2
    s.hip_position = [0.1, -0.1, 0.2, -0.2]
    s.knee_position = [0.6, -0.6, -0.6, 0.6]
    s.hip_velocity = [0.0] * LEGS
    s.knee_velocity = [0.0] * LEGS
    s.foot_force = [0.0] * LEGS
    s.last_action = [0.0] * (2 * LEGS)
    if nan:
        s.knee_velocity[2] = float('nan')
    return s


class Safety(unittest.TestCase):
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
        time.sleep(0.5)

    def test_1_runs_then_watchdog_commands_zero(self):
        for k in range(25):
            self.state_pub.publish(ant_state(k))
            time.sleep(0.02)
        got = self.commands.wait_for(lambda m: any(c.step == 24 and c.leg_index == 1 for c in m), 5.0)
        self.assertIsNotNone(got, 'leg 1 did not answer the states')
        answered = [c for c in got if c.step == 24 and c.leg_index == 1][0]
        self.assertEqual(answered.episode, 3, 'a command names the episode of the state it answers')
        self.assertGreater(abs(answered.hip_effort) + abs(answered.knee_effort), 0.0)
        stop = time.time()
        # No more state: within its watchdog timeout (0.3 s) the controller commands zero torque.
        # It answers no state (step NO_STATE), so a lock-step sim cannot take it for leg 1's answer.
        zero = self.commands.wait_for(
            lambda m: any(c.leg_index == 1 and c.step == LegCommand.NO_STATE and c.hip_effort == 0.0 and
                          c.knee_effort == 0.0 for c in m[len(got):]), 5.0)
        self.assertIsNotNone(zero, 'no zero-torque command after the state stopped')
        # Leg 1's own warning, with the launch file's ~watchdog_timeout (not the 0.5 s default).
        self.assertIsNotNone(self.rosout.wait_for(
            lambda m: any('leg 1: no state for 0.300 s' in x.msg for x in m), 5.0))
        self.assertLess(time.time() - stop, 5.0)

    def test_2_nan_state_is_rejected_with_zero_torque(self):
        n0 = len(self.commands.snapshot())
        self.state_pub.publish(ant_state(500, nan=True))
        got = self.commands.wait_for(lambda m: any(c.step == 500 and c.leg_index == 0 for c in m[n0:]), 5.0)
        self.assertIsNotNone(got, 'no command for the NaN state')
        for c in got[n0:]:
            if c.step == 500:
                self.assertEqual((c.hip_effort, c.knee_effort), (0.0, 0.0))
        self.assertIsNotNone(self.rosout.wait_for(
            lambda m: any(x.level >= Log.ERROR and 'rejected state' in x.msg for x in m), 5.0))

    def _odom(self):
        o = Odometry()
        o.header.stamp = rospy.Time.now()
        o.header.frame_id = 'odom'
        o.pose.pose.position.z = 0.55
        o.pose.pose.orientation.w = 1.0
        return o

    def _joints(self, names):
        j = JointState()
        j.header.stamp = rospy.Time.now()
        j.name = names
        j.position = [0.1] * len(names)
        j.velocity = [0.0] * len(names)
        return j

    def test_3_aggregator_rejects_wrong_size_joint_states(self):
        names = ['hip_%d' % i for i in range(LEGS)] + ['knee_%d' % i for i in range(LEGS)]
        n0 = len(self.aggregated.snapshot())
        self.odom_pub.publish(self._odom())
        time.sleep(0.1)
        bad = self._joints(names)
        bad.position = bad.position[:-1]  # 7 positions for 8 names
        self.joint_pub.publish(bad)
        self.joint_pub.publish(self._joints(names[:-1]))  # a joint is missing
        self.assertIsNotNone(self.rosout.wait_for(
            lambda m: any(x.level >= Log.ERROR and 'JointState rejected' in x.msg for x in m), 5.0))
        time.sleep(0.3)
        own = [s for s in self.aggregated.snapshot()[n0:] if list(s.hip_position) == [0.1] * LEGS]
        self.assertEqual(own, [], 'a rejected JointState produced an AntState')
        # The aggregator is still alive: a good JointState gives an AntState.
        self.odom_pub.publish(self._odom())
        time.sleep(0.1)
        self.joint_pub.publish(self._joints(names))
        got = self.aggregated.wait_for(lambda m: any(list(s.hip_position) == [0.1] * LEGS for s in m[n0:]), 5.0)
        self.assertIsNotNone(got, 'a valid JointState was not turned into an AntState')

    def test_3b_aggregator_rejects_missing_velocities_and_a_non_unit_orientation(self):
        names = ['hip_%d' % i for i in range(LEGS)] + ['knee_%d' % i for i in range(LEGS)]
        n0 = len(self.aggregated.snapshot())
        self.odom_pub.publish(self._odom())
        time.sleep(0.1)
        no_velocity = self._joints(names)
        no_velocity.position = [0.2] * len(names)
        no_velocity.velocity = []
        self.joint_pub.publish(no_velocity)
        self.assertIsNotNone(self.rosout.wait_for(
            lambda m: any(x.level >= Log.ERROR and 'no velocities' in x.msg for x in m), 5.0))
        unoriented = self._odom()
        unoriented.pose.pose.orientation.w = 0.0  # nav_msgs' default: no orientation at all
        self.odom_pub.publish(unoriented)
        time.sleep(0.1)
        joints = self._joints(names)
        joints.position = [0.2] * len(names)
        self.joint_pub.publish(joints)
        self.assertIsNotNone(self.rosout.wait_for(
            lambda m: any(x.level >= Log.ERROR and 'not a unit quaternion' in x.msg for x in m), 5.0))
        time.sleep(0.3)
        own = [s for s in self.aggregated.snapshot()[n0:] if list(s.hip_position) == [0.2] * LEGS]
        self.assertEqual(own, [], 'a JointState without velocities or an unoriented Odometry produced an AntState')

    def test_4_policy_with_wrong_dimensions_is_refused(self):
        rospy.wait_for_service('/robot/leg_1/load_policy', 10.0)
        load = rospy.ServiceProxy('/robot/leg_1/load_policy', LoadPolicy)
        d = tempfile.mkdtemp()
        try:
            shutil.copy(os.path.join(u.POLICY4, 'policy.pt'), d)
            info = json.load(open(os.path.join(u.POLICY4, 'policy.json')))
            info['obs_dim'] = 46  # an 8-leg observation for 4-leg weights
            json.dump(info, open(os.path.join(d, 'policy.json'), 'w'))
            r = load(d)
            self.assertFalse(r.success)
            self.assertIn('policy', r.message)
            self.assertFalse(load('/nonexistent/run').success)
            r = load(u.POLICY4)
            self.assertTrue(r.success, r.message)
            # An agsp policy in a controller that feeds it no prediction: refused, named.
            r = load(u.AGSP_POLICY4)
            self.assertFalse(r.success)
            self.assertIn('use_prediction', r.message)
            self.assertTrue(load(u.POLICY4).success)
        finally:
            shutil.rmtree(d)

    def test_4c_predictor_refuses_a_removed_feature_export(self):
        # Its tokens would need the modules' provisional actions, which the suite no longer builds.
        rospy.wait_for_service('/robot_pred/predictor/load_policy', 10.0)
        load = rospy.ServiceProxy('/robot_pred/predictor/load_policy', LoadPolicy)
        d = tempfile.mkdtemp()
        try:
            for f in os.listdir(u.AGSP_POLICY4):
                if os.path.isfile(os.path.join(u.AGSP_POLICY4, f)):
                    shutil.copy(os.path.join(u.AGSP_POLICY4, f), d)
            with open(os.path.join(d, 'policy.json')) as j:
                text = j.read()
            with open(os.path.join(d, 'policy.json'), 'w') as j:
                j.write(text.replace('"token_dim":', '"provisional_action": true, "token_dim":', 1))
            r = load(d)
            self.assertFalse(r.success)
            self.assertIn('provisional_action', r.message)
            r = load(u.AGSP_POLICY4)
            self.assertTrue(r.success, r.message)
        finally:
            shutil.rmtree(d)

    def test_5_silent_predictor_still_gets_commands(self):
        # States every 10 ms, faster than the 50 ms prediction timeout, and no predictor: each
        # wait runs from the first unanswered state, so the legs keep answering (on zeros).
        rospy.wait_for_service('/robot_agsp/leg_2/load_policy', 10.0)
        commands = u.Collector('/robot_agsp/leg_commands', LegCommand, queue_size=10000)
        pub = rospy.Publisher('/robot_agsp/state', AntState, queue_size=10)
        self.assertTrue(u.wait_for_subscribers(pub))
        time.sleep(0.3)
        for k in range(100):
            pub.publish(ant_state(1000 + k))
            time.sleep(0.01)
        got = commands.wait_for(lambda m: len([c for c in m if c.leg_index == 2 and c.step >= 1000 and
                                               c.step != LegCommand.NO_STATE]) >= 5, 5.0)
        self.assertIsNotNone(got, 'leg 2 answered fewer than 5 of 100 states without a predictor')
        # (The throttle of that warning is shared by the nodelets of one process: any leg's.)
        self.assertIsNotNone(self.rosout.wait_for(
            lambda m: any(': no prediction for step' in x.msg for x in m), 5.0))
        pub.unregister()

    def test_4b_a_malformed_parameter_is_named_in_the_log(self):
        # The nodelet loader swallows onInit's exception; the nodelet itself must log it. The load
        # runs here, not at launch: by now this node's /rosout subscription is connected to the
        # manager, so the line cannot be published before anyone listens.
        # leg_0: ~legs 5 (odd); leg_1: a prediction wait longer than its watchdog (a state older
        # than the watchdog would still be answered).
        cases = {'leg_0': lambda t: "'/robot_bad/leg_0/legs'" in t and 'expected' in t,
                 'leg_1': lambda t: '/robot_bad/leg_1/prediction_timeout is 0.6' in t and
                 'below /robot_bad/leg_1/watchdog_timeout' in t}
        for name, named in cases.items():
            loader = subprocess.Popen(['rosrun', 'nodelet', 'nodelet', 'load', 'agsp_leg_controller/LegControllerNodelet',
                                       '/robot_bad/manager', '__name:=' + name, '__ns:=/robot_bad'],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            try:
                found = self.rosout.wait_for(lambda m: any(named(x.msg) for x in m), 30.0)
            finally:
                loader.terminate()
                loader.wait(10.0)
            self.assertIsNotNone(found, 'no log line names the malformed parameter of /robot_bad/%s' % name)

    def test_5b_predictor_refuses_to_predict_on_unknown_actions(self):
        # Steps 0-9 of one episode; step 4 lacks last_action: the windows of steps 4-8 hold that
        # token (sequence length 5), so exactly those are answered valid = false.
        predictions = u.Collector('/robot_pred/predicted_dv', PredictedDv, queue_size=1000)
        pub = rospy.Publisher('/robot_pred/state', AntState, queue_size=20)
        self.assertTrue(u.wait_for_subscribers(pub))
        end = time.time() + 20.0
        while predictions.sub.get_num_connections() < 1 and time.time() < end:
            time.sleep(0.05)
        # Messages on a just-made connection can be lost: full states until one is predicted.
        warm = None
        for k in range(400):
            s = ant_state(k)
            s.episode = 8
            s.last_action = [0.3] * (2 * LEGS)
            pub.publish(s)
            time.sleep(0.05)
            warm = [p for p in predictions.snapshot() if p.episode == 8 and p.valid]
            if warm:
                break
        self.assertTrue(warm, 'the predictor never answered a full state with a prediction')
        for k in range(10):
            s = ant_state(k)
            s.episode = 9
            s.last_action = [] if k == 4 else [0.3] * (2 * LEGS)
            pub.publish(s)
            time.sleep(0.05)
        got = predictions.wait_for(lambda m: len([p for p in m if p.episode == 9]) >= 10, 10.0)
        self.assertIsNotNone(got, 'the predictor answered fewer than 10 states')
        valid = {p.step: p.valid for p in got if p.episode == 9}
        self.assertEqual([k for k in range(10) if not valid[k]], [4, 5, 6, 7, 8])
        self.assertIsNotNone(self.rosout.wait_for(
            lambda m: any('last_action is empty' in x.msg for x in m), 5.0))
        pub.unregister()

    def test_6_aggregator_keeps_the_control_period(self):
        # 20 JointStates stamped 10 ms apart: with ~control_period 0.05 exactly those stamped
        # 0, 50, 100 and 150 ms after the first become AntStates (stamps, not arrival times).
        names = ['hip_%d' % i for i in range(LEGS)] + ['knee_%d' % i for i in range(LEGS)]
        t0 = rospy.Time.now() + rospy.Duration(10.0)  # after every earlier JointState's stamp
        odom = self._odom()
        odom.header.stamp = t0 + rospy.Duration(0.1)
        self.odom_pub.publish(odom)
        time.sleep(0.1)
        n0 = len(self.aggregated.snapshot())
        for k in range(20):
            j = self._joints(names)
            j.header.stamp = t0 + rospy.Duration(0.01 * k)
            j.position = [0.4] * len(names)
            self.joint_pub.publish(j)
            time.sleep(0.01)
        time.sleep(0.5)
        own = [s for s in self.aggregated.snapshot()[n0:] if list(s.hip_position) == [0.4] * LEGS]
        self.assertEqual([round((s.header.stamp - t0).to_sec(), 3) for s in own], [0.0, 0.05, 0.1, 0.15])
        self.assertEqual([len(s.foot_force) for s in own], [0] * 4, 'the aggregator measures no contact forces')

    def test_7_knee_sign_flip_both_ways(self):
        # safety.test sets the aggregator's ~knee_sign_flip to [1, -1, 1, -1]: the robot's knee
        # angles reach the controllers in the model's sign, and the model's knee commands reach
        # the robot (joint_commands) in the robot's own.
        names = ['hip_%d' % i for i in range(LEGS)] + ['knee_%d' % i for i in range(LEGS)]
        self.odom_pub.publish(self._odom())
        time.sleep(0.1)
        n0 = len(self.aggregated.snapshot())
        j = self._joints(names)
        j.position = [0.7] * LEGS + [0.3] * LEGS
        j.velocity = [0.0] * LEGS + [0.5] * LEGS
        self.joint_pub.publish(j)
        got = self.aggregated.wait_for(lambda m: any(list(s.hip_position) == [0.7] * LEGS for s in m[n0:]), 5.0)
        self.assertIsNotNone(got, 'the JointState was not turned into an AntState')
        s = [s for s in got[n0:] if list(s.hip_position) == [0.7] * LEGS][0]
        self.assertEqual(list(s.knee_position), [0.3, -0.3, 0.3, -0.3])
        self.assertEqual(list(s.knee_velocity), [0.5, -0.5, 0.5, -0.5])
        relayed = u.Collector('/robot/joint_commands', JointState, queue_size=10000)
        pub = rospy.Publisher('/robot/leg_commands', LegCommand, queue_size=10)
        assert u.wait_for_subscribers(pub), 'the aggregator did not subscribe to leg_commands'
        time.sleep(0.5)  # the Collector's connection to the aggregator
        for leg in (0, 1):
            c = LegCommand()
            c.header.stamp = rospy.Time.now()
            c.leg_index = leg
            c.episode = 42
            c.step = 777
            c.hip_effort = 0.25
            c.knee_effort = 0.5
            pub.publish(c)
        want = {0: [0.25, 0.5], 1: [0.25, -0.5]}
        got = relayed.wait_for(lambda m: all(any(list(x.name) == ['hip_%d' % leg, 'knee_%d' % leg] and
                                                 list(x.effort) == e for x in m) for leg, e in want.items()), 5.0)
        self.assertIsNotNone(got, 'joint_commands did not carry the commands in the robot\'s knee sign: %s of %d' % (
            [(list(x.name), list(x.effort)) for x in relayed.snapshot() if 0.25 in x.effort], len(relayed.snapshot())))
        pub.unregister()


if __name__ == '__main__':
    rospy.init_node('safety_test')
    rostest.rosrun('agsp_sim', 'safety', Safety)
