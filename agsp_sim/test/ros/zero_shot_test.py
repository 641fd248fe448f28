#!/usr/bin/env python3
"""A local-view policy trained on 4 legs runs in the controllers of an 8-leg body; a full-view one is refused by name."""
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import rospy
import rostest
from agsp_msgs.msg import LegCommand
from agsp_msgs.srv import LoadPolicy

sys.path.insert(0, os.path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402

LEGS = 8
TINY_LOCAL = """module_view: local
warmup_steps: 200
hidden: [16, 16]
batch: 16
max_episode_steps: 100
eval_interval: 300
eval_episodes: 1
checkpoint_interval: 300
"""


class ZeroShot(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp()
        config = os.path.join(self.dir, 'local.yaml')
        with open(config, 'w') as f:
            f.write(TINY_LOCAL)
        self.run_dir = os.path.join(self.dir, 'run')
        subprocess.check_call(['rosrun', 'agsp_learner', 'agsp_train', '--legs', '4', '--method',
                               'baseline', '--steps', '300', '--config', config, '--out',
                               self.run_dir], stdout=subprocess.DEVNULL)

    def tearDown(self):
        shutil.rmtree(self.dir)

    def test_a_local_view_policy_of_another_body_runs_and_a_full_view_one_is_refused(self):
        load = {}
        for leg in range(LEGS):
            name = '/env0/leg_%d/load_policy' % leg
            rospy.wait_for_service(name, 20.0)
            load[leg] = rospy.ServiceProxy(name, LoadPolicy)
        r = load[1](u.POLICY4)  # 4-leg full view: tied to its body
        self.assertFalse(r.success)
        self.assertIn('runs only on the body it was trained on', r.message)
        commands = u.Collector('/env0/leg_commands', LegCommand, queue_size=10000)
        for leg in range(LEGS):
            r = load[leg](self.run_dir)
            self.assertTrue(r.success, r.message)
        # Without a policy a deployed controller commands zero torque: effort on leg 7 (a leg
        # the 4-leg body never had) comes from the policy on the 8-leg geometry.
        got = commands.wait_for(
            lambda m: any(c.leg_index == 7 and (c.hip_effort != 0.0 or c.knee_effort != 0.0)
                          for c in m), 60.0)
        self.assertIsNotNone(got, 'leg 7 never commanded a torque after its policy loaded')


if __name__ == '__main__':
    rospy.init_node('zero_shot_test')
    rostest.rosrun('agsp_sim', 'zero_shot', ZeroShot)
