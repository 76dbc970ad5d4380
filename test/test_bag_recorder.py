"""The bag recorder: every message published, of every type, ends up in a readable bag."""
import array

import pytest
import numpy as np
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from emg_hand_sim.forearm.recording import read_bag
from harness import spin_until
from msgfill import differences, random_message


@pytest.mark.faults
def test_recorder_loses_nothing_and_bag_reads_back(graph, ros_node, tmp_path, request):
    import myo_hand.msg as M
    from sensor_msgs.msg import JointState
    bag = tmp_path / "bag"
    rec = graph.start("bag_recorder", params={"output": str(bag)}, node_name="bag_recorder")
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    rng = np.random.default_rng(2)
    raw_pub = ros_node.create_publisher(M.EmgRaw, "/emg/raw", qos)
    js_pub = ros_node.create_publisher(JointState, "/joint_states", qos)
    sv_pub = ros_node.create_publisher(M.SensingVector, "/sensing_vector", qos)
    intent_pub = ros_node.create_publisher(M.UserIntent, "/emg/intent", latched)
    cue = random_message(M.UserIntent, rng)
    intent_pub.publish(cue)        # before the recorder subscribed: latched
    pubs = [raw_pub, js_pub, sv_pub, intent_pub]
    spin_until(ros_node, lambda: all(p.get_subscription_count() >= 1 for p in pubs), 30,
               "the recorder to subscribe to every topic", [rec])
    sent = {"/emg/raw": [], "/joint_states": [], "/sensing_vector": []}
    for k in range(3000):           # as fast as we can: well above the graph's rates
        m = M.EmgRaw()
        m.sequence, m.sample_rate, m.num_samples = k, 1000.0, 20
        m.channel_names = [f"ch{i}" for i in range(8)]
        m.data = array.array("f", rng.standard_normal(160).astype(np.float32).tobytes())
        raw_pub.publish(m)
        sent["/emg/raw"].append(m)
        if k % 2 == 0:
            j = JointState(name=["a", "b"], position=[float(k), 1.0])
            js_pub.publish(j)
            sent["/joint_states"].append(j)
        if k % 5 == 0:
            s = random_message(M.SensingVector, rng)
            sv_pub.publish(s)
            sent["/sensing_vector"].append(s)
    for p in pubs:
        assert p.wait_for_all_acked(__import__("rclpy").duration.Duration(seconds=20))
    rec.stop()
    assert "wrote" in rec.output(), rec.output()
    got = read_bag(bag)
    lost = sum(len(msgs) - len(got.get(topic, [])) for topic, msgs in sent.items())
    request.node.user_properties += [("tried", "5600 messages on 4 topics, full speed"),
                                     ("lost", str(lost))]
    for topic, msgs in sent.items():
        assert len(got.get(topic, [])) == len(msgs), (topic, len(got.get(topic, [])), len(msgs))
        # Every message whole, field by field, in the order sent.
        for k, (sent_msg, (_, recorded)) in enumerate(zip(msgs, got[topic])):
            diff = differences(sent_msg, recorded)
            assert not diff, (topic, k, diff)
    assert got["/emg/intent"][0][1].intent == cue.intent      # the latched cue too
    pos = [m.position[0] for _, m in got["/joint_states"]]
    assert pos == [float(k) for k in range(0, 3000, 2)], pos[-5:]
