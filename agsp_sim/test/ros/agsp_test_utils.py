"""Helpers shared by the suite's rostest scripts."""
import math
import os
import threading
import time

import rospy
from rosgraph_msgs.msg import Log

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..', '..'))
POLICY4 = os.path.join(REPO, 'results', 'ant4', 'baseline', 'seed2')
AGSP_POLICY4 = os.path.join(REPO, 'results', 'ant4', 'agsp', 'seed1')


class Collector(object):
    """Keeps every message of a topic (thread-safe)."""

    def __init__(self, topic, msg_type, queue_size=1000):
        self.lock = threading.Lock()
        self.msgs = []
        self.sub = rospy.Subscriber(topic, msg_type, self._cb, queue_size=queue_size, tcp_nodelay=True)

    def _cb(self, m):
        with self.lock:
            self.msgs.append(m)

    def snapshot(self):
        with self.lock:
            return list(self.msgs)

    def wait_for(self, pred, timeout):
        """Waits until pred(messages) is true; returns the messages then (or None on timeout)."""
        end = time.time() + timeout
        while time.time() < end and not rospy.is_shutdown():
            msgs = self.snapshot()
            if pred(msgs):
                return msgs
            time.sleep(0.02)
        return None


class RosoutWatcher(Collector):
    """Collects /rosout lines (every level; rostest runs no rosout node, so no /rosout_agg)."""

    def __init__(self):
        Collector.__init__(self, '/rosout', Log)

    def has(self, level, text):
        return any(m.level >= level and text in m.msg for m in self.snapshot())


def sim_diagnostics(msgs, name):
    """The key/value dicts of every /diagnostics status named name, in arrival order."""
    out = []
    for a in msgs:
        for st in a.status:
            if st.name == name:
                d = {kv.key: kv.value for kv in st.values}
                d['level'] = st.level
                d['message'] = st.message
                out.append(d)
    return out


def next_sim_status(collector, name, pred=lambda d: True, timeout=15.0):
    """The first status named name that arrives from now on (in a /diagnostics Collector) and
    satisfies pred, as a sim_diagnostics dict; None on timeout."""
    seen = len(collector.snapshot())
    got = collector.wait_for(lambda m: any(pred(d) for d in sim_diagnostics(m[seen:], name)), timeout)
    return None if got is None else [d for d in sim_diagnostics(got[seen:], name) if pred(d)][0]


def wait_for_subscribers(pub, n=1, timeout=20.0):
    end = time.time() + timeout
    while pub.get_num_connections() < n and time.time() < end:
        time.sleep(0.05)
    return pub.get_num_connections() >= n


def episode_reaching(msgs, steps, start=0):
    """The states of the first whole episode after msgs[start] (from its step 0) that reached
    `steps` steps, or None."""
    later = msgs[start:]
    for k, s0 in enumerate(later):
        if s0.step == 0:
            ep = [x for x in later[k:] if x.episode == s0.episode]
            if any(x.step >= steps for x in ep):
                return ep
    return None


def horizontal_distance(a, b):
    return math.hypot(a.torso_pose.position.x - b.torso_pose.position.x,
                      a.torso_pose.position.y - b.torso_pose.position.y)
