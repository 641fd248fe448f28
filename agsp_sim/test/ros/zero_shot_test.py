#!/usr/bin/env python3
"""Local-view policies trained on 4 legs run on an 8-leg body (baseline; agsp with pooled tokens); policies tied to their body are refused by name."""
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import rospy
import rostest
from agsp_msgs.msg import LegCommand, PredictedDv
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


def train(directory, method, extra=''):
    config = os.path.join(directory, method + '.yaml')
    with open(config, 'w') as f:
        f.write(TINY_LOCAL + extra)
    run_dir = os.path.join(directory, method)
    subprocess.check_call(['rosrun', 'agsp_learner', 'agsp_train', '--legs', '4', '--method', method,
                           '--steps', '600', '--config', config, '--out', run_dir],
                          stdout=subprocess.DEVNULL)
    return run_dir


def services(ns, names):
    out = {}
    for n in names:
        rospy.wait_for_service('/%s/%s/load_policy' % (ns, n), 30.0)
        out[n] = rospy.ServiceProxy('/%s/%s/load_policy' % (ns, n), LoadPolicy)
    return out


class ZeroShot(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp()
        self.run_dir = train(self.dir, 'baseline')

    def tearDown(self):
        shutil.rmtree(self.dir)

    def test_a_local_view_policy_of_another_body_runs_and_a_full_view_one_is_refused(self):
        load = services('env0', ['leg_%d' % leg for leg in range(LEGS)])
        load = {leg: load['leg_%d' % leg] for leg in range(LEGS)}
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

    def test_an_agsp_policy_with_pooled_tokens_runs_with_its_predictor_on_another_body(self):
        run_dir = train(self.dir, 'agsp', 'agsp_tokens: pooled\npredictor_interval: 200\n'
                                          'predictor_updates: 5\nagsp_layers: 1\nagsp_d_model: 8\n'
                                          'agsp_heads: 2\n')
        load = services('env1', ['predictor'] + ['leg_%d' % leg for leg in range(LEGS)])
        r = load['predictor'](u.AGSP_POLICY4)  # whole-body tokens of 4 legs
        self.assertFalse(r.success)
        self.assertIn('whole-body tokens', r.message)
        r = load['leg_1'](u.AGSP_POLICY4)
        self.assertFalse(r.success)
        self.assertIn('runs only on the body it was trained on', r.message)
        predictions = u.Collector('/env1/predicted_dv', PredictedDv, queue_size=10000)
        commands = u.Collector('/env1/leg_commands', LegCommand, queue_size=10000)
        for name, srv in load.items():
            r = srv(run_dir)
            self.assertTrue(r.success, '%s: %s' % (name, r.message))
        got = predictions.wait_for(lambda m: any(p.valid for p in m), 60.0)
        self.assertIsNotNone(got, 'the predictor never predicted on the 8-leg body')
        got = commands.wait_for(
            lambda m: any(c.leg_index == 7 and (c.hip_effort != 0.0 or c.knee_effort != 0.0)
                          for c in m), 60.0)
        self.assertIsNotNone(got, 'leg 7 never commanded a torque after its policy loaded')


if __name__ == '__main__':
    rospy.init_node('zero_shot_test')
    rostest.rosrun('agsp_sim', 'zero_shot', ZeroShot)
