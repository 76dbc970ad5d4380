"""Messages several nodes build the same way (rclpy, myo_hand messages): the EMG sources'
chunks, poses in the world frame; and what a reader learns of a serialized chunk before
it deserializes it."""
from __future__ import annotations

import array
import struct

import numpy as np

from emg_hand_sim.common.stamps import sec_to_stamp


def emg_raw(stamp: float, frame_id: str, sample_rate: float, channel_names, rows,
            sequence: int, source: str):
    """A myo_hand/EmgRaw chunk of ``source`` (the publishing node's fully qualified name):
    ``rows`` (samples x channels) [V] whose first sample was taken at ``stamp`` [s]."""
    from myo_hand.msg import EmgRaw
    msg = EmgRaw()
    msg.header.stamp = sec_to_stamp(stamp, type(msg.header.stamp))
    msg.header.frame_id = frame_id
    msg.source = source
    msg.sample_rate = float(sample_rate)
    msg.channel_names = list(channel_names)
    msg.num_samples = len(rows)
    data = array.array("f")
    data.frombytes(np.ascontiguousarray(rows, dtype=np.float32).tobytes())
    msg.data = data
    msg.sequence = sequence
    return msg


def world_pose(stamp, position, orientation):
    """A geometry_msgs/PoseStamped in the world frame: ``position`` [m], ``orientation``
    (x, y, z, w), stamped ``stamp`` (a builtin_interfaces/Time)."""
    from geometry_msgs.msg import PoseStamped
    ps = PoseStamped()
    ps.header.stamp = stamp
    ps.header.frame_id = "world"
    ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = map(float, position)
    (ps.pose.orientation.x, ps.pose.orientation.y, ps.pose.orientation.z,
     ps.pose.orientation.w) = map(float, orientation)
    return ps


def raw_emg_source(serialized: bytes) -> str | None:
    """The ``source`` of a serialized myo_hand/EmgRaw (CDR, as DDS delivers it), read
    without deserializing the message: after the 4-byte encapsulation header, the
    header's stamp (8 bytes) and frame id (a 4-byte length, counting its terminating
    zero, and its bytes), the source string aligned on 4 bytes; None where the bytes do
    not hold one (the message is then deserialized whole)."""
    try:
        order = "<" if serialized[1] & 1 else ">"
        (n,) = struct.unpack_from(order + "I", serialized, 12)
        at = 16 + n
        at += -(at - 4) % 4                 # alignment counts from after the header
        (m,) = struct.unpack_from(order + "I", serialized, at)
        if m == 0 or at + 4 + m > len(serialized) or serialized[at + 4 + m - 1] != 0:
            return None
        return serialized[at + 4:at + 3 + m].decode("utf-8")
    except (IndexError, struct.error, UnicodeDecodeError):
        return None
