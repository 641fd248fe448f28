#!/usr/bin/env python3
"""The suite's rviz config parses and names what a running sim provides: the fixed frame in tf,
the marker topic, the robot description (with the frames rviz follows)."""
import os
import time
import unittest

import rospy
import rostest
import yaml
from tf2_msgs.msg import TFMessage

RVIZ = os.path.join(os.path.dirname(__file__), '..', '..', 'rviz', 'agsp.rviz')


def displays(cfg):
    return {d['Class']: d for d in cfg['Visualization Manager']['Displays']}


class RvizConfig(unittest.TestCase):
    def test_config_names_existing_topics_and_frames(self):
        cfg = yaml.safe_load(open(RVIZ))
        d = displays(cfg)
        for cls in ('rviz/RobotModel', 'rviz/TF', 'rviz/MarkerArray', 'rviz/Grid'):
            self.assertIn(cls, d)
        fixed = cfg['Visualization Manager']['Global Options']['Fixed Frame']
        target = cfg['Visualization Manager']['Views']['Current']['Target Frame']
        description = rospy.get_param('/env0/' + d['rviz/RobotModel']['Robot Description'])
        self.assertIn('<link name="%s"' % target, description)
        marker_topic = d['rviz/MarkerArray']['Marker Topic']
        end = time.time() + 20
        topics = {}
        while time.time() < end and marker_topic not in topics:
            topics = dict(rospy.get_published_topics())
            time.sleep(0.2)
        self.assertEqual(topics.get(marker_topic), 'visualization_msgs/MarkerArray')
        tf = rospy.wait_for_message('/tf', TFMessage, timeout=20)
        frames = {(t.header.frame_id, t.child_frame_id) for t in tf.transforms}
        self.assertIn((fixed, target), frames)

    def test_window_fits_a_1280x800_screen(self):
        # Room for a title bar and a panel on a 1280x800 laptop screen.
        geometry = yaml.safe_load(open(RVIZ))['Window Geometry']
        self.assertLessEqual(geometry['Width'], 1280)
        self.assertLessEqual(geometry['Height'], 720)


if __name__ == '__main__':
    rospy.init_node('rviz_config_test')
    rostest.rosrun('agsp_sim', 'rviz_config', RvizConfig)
