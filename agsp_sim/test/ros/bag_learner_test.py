#!/usr/bin/env python3
"""Record transitions of a live sim into a bag; the learner node learns from it (critic loss
falls), refuses a corrupt bag, skips a damaged record, and resumes from its checkpoint after being killed."""
import io
import math
import os
import struct
import re
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import rosbag
import rospy
import rostest
from agsp_msgs.msg import TrainingStatus, Transition

sys.path.insert(0, os.path.dirname(__file__))
import agsp_test_utils as u  # noqa: E402

TMP = tempfile.mkdtemp(prefix='agsp_bag_test_')
BAG = os.path.join(TMP, 'ant4.bag')
CONFIG = os.path.join(TMP, 'learner.yaml')
N = 2000


def learner_cmd(run_dir, steps, bag=BAG, name='learner_from_bag'):
    return ['rosrun', 'agsp_learner', 'learner_node', '__name:=' + name, '_bag:=' + bag, '_run_dir:=' + run_dir,
            '_config:=' + CONFIG, '_legs:=4', '_method:=baseline', '_steps:=%d' % steps, '_status_every:=100',
            '_wait_for_subscribers:=10.0']


class BagLearner(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(CONFIG, 'w') as f:
            # Most of the bag is in the buffer before learning starts and a short horizon lets the
            # critic converge: on (almost) fixed data its TD loss must fall.
            f.write('warmup_steps: 1000\nhidden: [64, 64]\nbatch: 64\neval_interval: 100000\n'
                    'checkpoint_interval: 400\nreplay_capacity: 10000\ngamma: 0.5\nupdates_per_step: 4\n')
        trans = u.Collector('/transitions', Transition, queue_size=10000)
        got = trans.wait_for(lambda m: len(m) >= N, 120.0)
        assert got is not None, 'the sim did not publish %d transitions' % N
        trans.sub.unregister()
        with rosbag.Bag(BAG, 'w') as bag:
            for t in got[:N]:
                bag.write('/transitions', t)
        cls.transitions = got[:N]

    def test_1_learns_from_the_bag(self):
        run_dir = os.path.join(TMP, 'from_bag')
        status = u.Collector('/learner/status', TrainingStatus)
        p = subprocess.run(learner_cmd(run_dir, N), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=240)
        out = p.stdout.decode()
        self.assertEqual(p.returncode, 0, out)
        self.assertIn('bag done: %d transitions learned from' % N, out)
        for f in ('config.yaml', 'metrics.csv', 'eval.csv', 'policy.json', 'policy.pt', 'checkpoint.bin'):
            self.assertTrue(os.path.exists(os.path.join(run_dir, f)), f)
        time.sleep(1.0)
        losses = [s.critic_loss for s in status.snapshot() if s.env_steps > 1000 and math.isfinite(s.critic_loss)]
        self.assertGreaterEqual(len(losses), 6, 'too few TrainingStatus messages: %r of %d; %s' % (
            losses, len(status.snapshot()), out[-2000:]))
        self.assertLess(losses[-1], losses[0], 'critic loss did not fall: %r' % losses)

    def test_2_corrupt_bag_is_refused(self):
        bad = os.path.join(TMP, 'corrupt.bag')
        with open(bad, 'wb') as f:
            f.write(b'#ROSBAG V2.0\n' + os.urandom(4096))
        p = subprocess.run(learner_cmd(os.path.join(TMP, 'corrupt_run'), N, bag=bad, name='corrupt_learner'),
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
        out = p.stdout.decode()
        self.assertEqual(p.returncode, 1, out)  # a clean error exit, not a crash
        self.assertRegex(out, r"cannot read bag|is corrupt after \d+ transitions")

    def test_2a_a_mix_of_bodies_and_a_bad_config_are_refused_by_the_keys_name(self):
        for i, (extra, key) in enumerate([('module_view: local\ntrain_legs: [4, 6]\n', "config key 'train_legs'"),
                                          ('bogus_key: 1\n', "unknown key 'bogus_key'")]):
            config = os.path.join(TMP, 'refused%d.yaml' % i)
            with open(config, 'w') as f:
                f.write(extra)
            cmd = learner_cmd(os.path.join(TMP, 'refused_run%d' % i), N, name='refused_learner%d' % i)
            cmd[cmd.index('_config:=' + CONFIG)] = '_config:=' + config
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
            out = p.stdout.decode()
            self.assertEqual(p.returncode, 1, out)
            self.assertIn(key, out)

    def test_2b_a_damaged_record_is_skipped_not_the_rest_of_the_bag(self):
        damaged_bag = os.path.join(TMP, 'one_damaged.bag')
        buf = io.BytesIO()
        self.transitions[300].serialize(buf)
        short = buf.getvalue()[:len(buf.getvalue()) // 2]  # its arrays now run past the record's end
        # A record of the right size whose first joint array claims 2^28 values: ROS would
        # allocate 2 GB for it before failing; the layout check refuses it first.
        huge = bytearray(buf.getvalue())
        t = self.transitions[300]
        hip = 16 + len(t.header.frame_id) + 10 + 16 + len(t.state.header.frame_id) + 4 + 4 + 2 + 56 + 48
        huge[hip:hip + 4] = struct.pack('<I', 1 << 28)
        with rosbag.Bag(damaged_bag, 'w') as bag:
            for t in self.transitions[:300]:
                bag.write('/transitions', t)
            bag.write('/transitions', (Transition._type, short, Transition._md5sum, Transition), raw=True)
            bag.write('/transitions', (Transition._type, bytes(huge), Transition._md5sum, Transition), raw=True)
            for t in self.transitions[300:600]:
                bag.write('/transitions', t)
        p = subprocess.run(learner_cmd(os.path.join(TMP, 'damaged_run'), 600, bag=damaged_bag, name='damaged_learner'),
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
        out = p.stdout.decode()
        self.assertEqual(p.returncode, 0, out)
        self.assertIn('bag message 300 is damaged', out)
        self.assertIn("past the record's end", out)
        self.assertIn('bag message 301 is damaged: state.hip_position claims 268435456 values', out)
        self.assertIn('bag done: 600 transitions learned from, 2 skipped', out)

    def test_2c_a_bag_of_another_message_definition_is_an_error(self):
        # Transitions recorded with another agsp_msgs (another MD5): none can be read, and the
        # learner says so and exits 1 instead of reporting an empty run as done.
        old_bag = os.path.join(TMP, 'other_md5.bag')
        with rosbag.Bag(old_bag, 'w') as bag:
            for t in self.transitions[:50]:
                buf = io.BytesIO()
                t.serialize(buf)
                bag.write('/transitions', (Transition._type, buf.getvalue(), '0' * 32, Transition), raw=True)
        p = subprocess.run(learner_cmd(os.path.join(TMP, 'other_md5_run'), 50, bag=old_bag, name='other_md5_learner'),
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
        out = p.stdout.decode()
        self.assertEqual(p.returncode, 1, out)
        self.assertIn('of another definition (MD5 ' + '0' * 32, out)
        self.assertIn('nothing in bag', out)

    def test_3_killed_learner_resumes_from_its_checkpoint(self):
        run_dir = os.path.join(TMP, 'killed')
        ckpt = os.path.join(run_dir, 'checkpoint.bin')
        p = subprocess.Popen(learner_cmd(run_dir, N, name='killed_learner'), stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, preexec_fn=os.setsid)
        end = time.time() + 120
        while not os.path.exists(ckpt) and time.time() < end and p.poll() is None:
            time.sleep(0.05)
        self.assertTrue(os.path.exists(ckpt), 'no checkpoint was written')
        os.killpg(p.pid, signal.SIGKILL)  # mid-run, no clean shutdown
        p.wait()
        r = subprocess.run(learner_cmd(run_dir, N, name='resumed_learner'), stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, timeout=240)
        out = r.stdout.decode()
        self.assertEqual(r.returncode, 0, out)
        self.assertIn('resumed', out)
        self.assertIn('done at %d env steps' % N, out)
        # The resumed learner continues where its checkpoint was and learns from each bagged
        # transition once: resumed-at + learned-after == the bag.
        at = int(re.search(r'resumed at (\d+) env steps', out).group(1))
        used = int(re.search(r'bag done: (\d+) transitions learned from', out).group(1))
        self.assertGreater(at, 0)
        self.assertEqual(at + used, N, out)


if __name__ == '__main__':
    rospy.init_node('bag_learner_test')
    rostest.rosrun('agsp_sim', 'bag_learner', BagLearner)
