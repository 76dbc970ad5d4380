"""The QoS profiles of the graph's topics, as the README's topic table lists them.

A publisher uses its topic's profile from :data:`TOPIC_QOS`; a subscriber uses the same
profile, :data:`STREAM_IN` for the EMG streams, or :data:`LATEST` where only the newest
message counts.
"""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def _reliable(depth: int, latched: bool = False) -> QoSProfile:
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


#: The streams of the EMG pipeline, as their publishers offer them: deep enough for 10 s
#: of a late reader at 40 Hz, and kept (transient local) for a reader that asks, so that
#: the recorder, which subscribes once it sees a topic, has a stream from its first
#: message, and a recorder restarted within 10 s misses nothing (one restarted on a
#: loaded machine subscribed 5.4 s after its predecessor's death).
STREAM = _reliable(400, latched=True)
#: The same streams as the pipeline's nodes take them: only what comes after they
#: subscribed (volatile), never a stale backlog of EMG to act on.
STREAM_IN = _reliable(200)
#: [s] A stream's subscription with a matched publisher that has taken no message at all
#: this long is created anew (:func:`emg_hand_sim.common.links.linked_subscription`): the
#: streams come at 40 Hz.
STREAM_SILENCE = 5.0
#: Intent cues: every change, the last ones kept for a late subscriber (the recorder).
CUES = _reliable(10, latched=True)
#: Commands sent to the intent source by a person, GUI or test.
INTENT_COMMAND = _reliable(10)
#: The controller's and the simulator's outputs.
CONTROL = _reliable(100)
#: The simulated clock: a second of it (200 messages) for a reader that stalls (the
#: recorder, flushing its bag, once missed 16 with 10 kept).
CLOCK = _reliable(200)
#: For subscriptions where only the newest message counts (hand_sim's actuator commands
#: and the arm's pose, the controller's view of the hand: joint states, contacts, object
#: pose): a command or a state is superseded by the next. With a deep queue the messages
#: that pile up while a callback runs are taken one per executor round, each late by the
#: whole backlog (seen: hand_sim 0.85 s behind the controller, the closing digits still at
#: rest).
LATEST = _reliable(1)

#: Each topic of the graph (relative name, as the nodes create them) and its profile.
TOPIC_QOS = {
    "emg/raw": STREAM,
    "emg/intent": CUES,
    "emg/intent_command": INTENT_COMMAND,
    "emg/features": STREAM,
    "sensing_vector": STREAM,
    "hand/actuator_command": CONTROL,
    "grasp_controller/state": CONTROL,
    "joint_states": CONTROL,
    "hand/contacts": CONTROL,
    "object/pose": CONTROL,
    "hand/base_pose": CONTROL,
    "arm/base_pose": CONTROL,
    "task/stage": CUES,
    "clock": CLOCK,
}
