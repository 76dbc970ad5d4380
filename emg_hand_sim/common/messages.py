"""Messages every EMG source builds the same way (rclpy, myo_hand messages)."""
from __future__ import annotations

import array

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
