#!/usr/bin/env python3
"""The ROS training path as launched by a user: the learner learns from the sim's transitions
(its default config), writes the agsp_train run layout, and the bag of a first run is recorded."""
import os
import sys
import time
import unittest

import rospy
import rostest
from agsp_msgs.msg import TrainingStatus

sys.path.insert(0, os.path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402

STEPS = 1200


class RosTraining(unittest.TestCase):
    def test_the_launch_trains_and_records(self):
        run_dir = rospy.get_param('~run_dir')
        status = u.Collector('/learner/status', TrainingStatus)
        end = time.time() + 200
        done = False
        while time.time() < end and not rospy.is_shutdown() and not done:
            done = any(s.env_steps >= STEPS for s in status.snapshot())
            time.sleep(0.5)
        self.assertTrue(done, 'the learner did not reach %d env steps' % STEPS)
        for f in ('config.yaml', 'metrics.csv', 'eval.csv'):
            self.assertTrue(os.path.exists(os.path.join(run_dir, f)), f)
        with open(os.path.join(run_dir, 'metrics.csv')) as m:
            rows = m.read().splitlines()
        self.assertGreater(len(rows), 2)
        with open(os.path.join(run_dir, 'config.yaml')) as c:
            self.assertIn('critic: joint', c.read())  # the default recipe
        # record:=true on a first run: the run directory did not exist when rosbag started.
        bags = [f for f in os.listdir(run_dir) if f.startswith('train.bag')]
        self.assertTrue(bags, os.listdir(run_dir))


if __name__ == '__main__':
    rospy.init_node('ros_training_test')
    rostest.rosrun('agsp_sim', 'ros_training', RosTraining)
