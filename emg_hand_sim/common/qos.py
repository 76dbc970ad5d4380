"""The QoS profiles of the graph's topics, as the README's topic table lists them.

A publisher uses its topic's profile from :data:`TOPIC_QOS`; a subscriber uses the same
profile, or :data:`LATEST` where only the newest message counts.
"""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def _reliable(depth: int, latched: bool = False) -> QoSProfile:
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


#: The streams of the EMG pipeline: deep enough for a few seconds of a late reader.
STREAM = _reliable(200)
#: Intent cues: every change, the last ones kept for a late subscriber (the recorder).
CUES = _reliable(10, latched=True)
#: Commands sent to the intent source by a person, GUI or test.
INTENT_COMMAND = _reliable(10)
#: The controller's and the simulator's outputs.
CONTROL = _reliable(100)
#: The simulated clock.
CLOCK = _reliable(10)
#: For subscriptions where only the newest message counts (hand_sim's actuator commands,
#: the controller's view of the hand: joint states, contacts, object pose): a command or
#: a state is superseded by the next. With a deep queue the messages that pile up while a
#: callback runs are taken one per executor round, each late by the whole backlog (seen:
#: hand_sim 0.85 s behind the controller, the closing digits still at rest).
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
    "clock": CLOCK,
}
