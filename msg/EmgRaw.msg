# One chunk of multi-channel surface EMG, exactly as a device driver publishes it.
# Topic /emg/raw. This is the contract a real EMG device must honour (docs/device.md,
# "What the driver publishes"): nothing downstream knows whether it is synthetic.

# stamp: acquisition time of the FIRST sample of this chunk (sample k of the chunk was
#        taken at stamp + k / sample_rate). frame_id: name of the electrode array / device.
std_msgs/Header header

# Who publishes the stream: the driver's fully qualified node name (e.g. "/emg_source"),
# the same when the driver restarts. emg_features takes the chunks of one source, the
# stream's owner, and ignores the others' (docs/device.md, "One owner per stream").
string source

# [Hz] samples per second of every channel; must stay constant for a stream.
float64 sample_rate

# One name per channel, in the column order of `data` (e.g. "ch0".."ch7").
string[] channel_names

# Number of samples per channel in this chunk (rows of `data`).
uint32 num_samples

# [V] electrode potential at the amplifier input, row-major, one row per sample:
# data[s * len(channel_names) + c] is sample s of channel c. Length num_samples * channels.
float32[] data

# Chunk counter of the source: 0 for its first chunk, +1 for every chunk it publishes. A
# jump of more than one tells the receiver that chunks were lost. emg_features places its
# windows on a grid that starts at sample sequence * num_samples of the first chunk it
# receives, so that a late start or a replay cuts the windows the source's stream had.
uint64 sequence
