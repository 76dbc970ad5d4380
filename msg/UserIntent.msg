# A user intent: which motion class the user is performing and how strongly.
# Published by the EMG source on /emg/intent as the cue of what its synthetic EMG
# expresses (the label a calibration recording needs); accepted on /emg/intent_command
# to drive the synthetic forearm live (from a person, a GUI or a test).

# stamp: time from which this intent holds.
std_msgs/Header header

# Motion class names of the synthetic forearm. Grasp selections are "select_" followed
# by a grasp name from config/grasps.yaml (e.g. "select_lateral").
string REST=rest
string HAND_OPEN=hand_open
string HAND_CLOSE=hand_close
string WRIST_PRONATION=wrist_pronation
string WRIST_SUPINATION=wrist_supination
string WRIST_FLEXION=wrist_flexion
string WRIST_EXTENSION=wrist_extension
string GRASP_SELECT_PREFIX=select_

# One of the class names above.
string intent

# [1] contraction level, 0 (relaxed) to 1 (maximum voluntary contraction).
float64 level
