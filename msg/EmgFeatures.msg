# The features of one analysis window of filtered EMG, for every channel.
# Topic /emg/features, one message per window increment.

# stamp: time of the LAST sample in the window (when the features can first exist in a
#        causal system). frame_id: copied from the raw EMG.
std_msgs/Header header

# Time of the FIRST sample in the window.
builtin_interfaces/Time window_start

# [s] window length and increment between consecutive windows.
float64 window_length
float64 window_increment

# [Hz] sample rate of the raw EMG the window was cut from.
float64 sample_rate

# Index of this window since the features node started (0, 1, 2, ...).
uint64 window_index

# Bit flags about the samples in this window.
uint32 FLAG_GAP=1        # chunks were lost inside or just before this window
uint32 FLAG_RESTARTED=2  # the filters were reset (stream restarted) for this window
uint32 flags

# Channel order of `values`, copied from the raw EMG.
string[] channel_names

# Feature names, in the order of `values` (docs/signal_processing.md: MAV, WL, ZC, SSC, RMS,
# MNF, MDF, DWT_E<level>, each with its unit).
string[] feature_names

# Feature-major: values[f * len(channel_names) + c] is feature f of channel c.
float64[] values
