#!/usr/bin/env python3
"""The ROS training path as launched by a user: the learner learns from the sim's transitions
(its default config), writes the agsp_train run layout, and the bag of a first run is recorded."""
import os
import sys
import time
import unittest

import rospy
import rostest
import yaml
from agsp_msgs.msg import PolicyUpdate, TrainingStatus

sys.path.insert(0, os.path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402

STEPS = 1200


class RosTraining(unittest.TestCase):
    def test_the_launch_trains_and_records(self):
        run_dir = rospy.get_param('~run_dir')
        status = u.Collector('/learner/status', TrainingStatus)
        updates = u.Collector('/learner/policy_update', PolicyUpdate)
        end = time.time() + 200
        done = False
        while time.time() < end and not rospy.is_shutdown() and not done:
            # The first PolicyUpdate comes at the end of the warm-up (10000 steps by default).
            done = any(s.env_steps >= STEPS for s in status.snapshot()) and updates.snapshot()
            time.sleep(0.5)
        self.assertTrue(done, 'the learner did not reach %d env steps and its first PolicyUpdate'
                        % STEPS)
        for f in ('config.yaml', 'metrics.csv', 'eval.csv'):
            self.assertTrue(os.path.exists(os.path.join(run_dir, f)), f)
        with open(os.path.join(run_dir, 'metrics.csv')) as m:
            rows = m.read().splitlines()
        self.assertGreater(len(rows), 2)
        with open(os.path.join(run_dir, 'config.yaml')) as c:
            config = c.read()
        self.assertIn('critic: joint', config)  # the default recipe
        # The leg controllers explore with the learner's noise: it comes with every PolicyUpdate.
        for p in updates.snapshot():
            self.assertEqual(p.exploration_noise, yaml.safe_load(config)['exploration_noise'])
        # record:=true on a first run: the run directory did not exist when rosbag started.
        bags = [f for f in os.listdir(run_dir) if f.startswith('train.bag')]
        self.assertTrue(bags, os.listdir(run_dir))


if __name__ == '__main__':
    rospy.init_node('ros_training_test')
    rostest.rosrun('agsp_sim', 'ros_training', RosTraining)
