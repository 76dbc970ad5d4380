"""A stream's subscription that matches its publisher and takes nothing is created anew
(emg_hand_sim.common.links.linked_subscription with ``silent_after``), as a restarted
node's subscription was seen to do after a kill -9; a stream that flows, or stalls once
it has flowed, is never touched, and a publisher that stays silent is subscribed to anew
ever more rarely."""
import time

import pytest
from std_msgs.msg import Int32

from emg_hand_sim.common import qos
from emg_hand_sim.common.links import linked_subscription
from harness import spin_until

pytestmark = pytest.mark.faults
SILENT_AFTER = 0.3     # [s]


@pytest.fixture
def publisher(rclpy_context, ros_node):
    node = rclpy_context.create_node(ros_node.get_name() + "_pub")
    yield node.create_publisher(Int32, ros_node.get_name(), qos.STREAM)
    node.destroy_node()


def subscribe(ros_node, publisher, taken, silent_after=SILENT_AFTER):
    linked_subscription(ros_node, Int32, ros_node.get_name(), lambda m: taken.append(m.data),
                        qos.STREAM_IN, silent_after=silent_after)
    spin_until(ros_node, lambda: publisher.get_subscription_count() == 1, 10, "the match")


def flowing(ros_node, publisher, taken):
    """Publish until the stream comes (both ends matched), within 10 s."""
    end = time.monotonic() + 10
    while not taken:
        assert time.monotonic() < end, "the stream never came"
        stream(ros_node, publisher, 0.1)


def stream(ros_node, publisher, seconds, start=0):
    """Publish at 50 Hz for ``seconds``, spinning; the subscriptions seen meanwhile."""
    seen, k = [], start
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        publisher.publish(Int32(data=k))
        k += 1
        spin_until(ros_node, lambda t=time.monotonic() + 0.02: time.monotonic() > t, 1)
        seen.append(tuple(ros_node.subscriptions))
    return seen


def test_a_flowing_stream_keeps_its_subscription(ros_node, publisher):
    # Silent after 1 s: longer than this process may stall on two loaded cores.
    taken = []
    subscribe(ros_node, publisher, taken, silent_after=1.0)
    flowing(ros_node, publisher, taken)
    n_before = len(taken)
    seen = stream(ros_node, publisher, 5.0)
    assert len(set(seen)) == 1, "a subscription that takes its stream was replaced"
    assert len(taken) - n_before > 0.8 * len(seen)


def test_a_subscription_that_takes_nothing_is_replaced_and_the_stream_comes_back(
        ros_node, publisher):
    taken = []
    linked_subscription(ros_node, Int32, ros_node.get_name(), lambda m: taken.append(m.data),
                        qos.STREAM_IN, silent_after=SILENT_AFTER)
    # The fault: the subscription matches in DDS, but the node takes nothing from it.
    link = ros_node._input_links._links[-1]
    deaf = link.sub
    ros_node._subscriptions.remove(deaf)
    spin_until(ros_node, lambda: publisher.get_subscription_count() == 1, 10, "the match")
    try:
        seen = stream(ros_node, publisher, 5.0)
    finally:
        deaf.destroy()
    # The link holds a subscription of the node's own, not the deaf one.
    assert link.sub is not deaf and link.sub in seen[-1], "the silent subscription was kept"
    assert len(taken) > 50 and taken[-1] >= len(seen) - 25, taken[-5:]


def test_a_stream_that_stalls_after_it_flowed_keeps_its_subscription(ros_node, publisher):
    """What the subscription has yet to deliver (a reliable repair, a publisher's pause)
    is not thrown away with it."""
    taken = []
    subscribe(ros_node, publisher, taken)
    flowing(ros_node, publisher, taken)
    before = tuple(ros_node.subscriptions)
    spin_until(ros_node, lambda t=time.monotonic() + 6 * SILENT_AFTER: time.monotonic() > t, 5)
    seen = stream(ros_node, publisher, 1.0, start=1000)
    assert set(seen) == {before}
    assert taken[-1] >= 1000


def test_a_silent_publisher_is_subscribed_to_anew_ever_more_rarely(ros_node, publisher):
    taken = []
    subscribe(ros_node, publisher, taken)
    changes, last = [], tuple(ros_node.subscriptions)
    end = time.monotonic() + 12 * SILENT_AFTER
    while time.monotonic() < end:
        spin_until(ros_node, lambda t=time.monotonic() + 0.02: time.monotonic() > t, 1)
        if tuple(ros_node.subscriptions) != last:
            last = tuple(ros_node.subscriptions)
            changes.append(time.monotonic())
    # Waits of 0.3, 0.6, 1.2, 2.4 s (each from the subscription anew, plus up to a poll
    # and the new match): 3 in the 3.6 s (2 if the machine delays the polls), never one
    # every 0.3 s.
    assert 2 <= len(changes) <= 3, changes
    gaps = [b - a for a, b in zip(changes, changes[1:])]
    assert all(g > 1.5 * SILENT_AFTER for g in gaps), gaps
