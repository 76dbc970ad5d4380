# State of the grasp controller: the hand opening/closing state machine of
# Peerdeman et al., Fig. 3. Topic /grasp_controller/state, on every change and at a
# low fixed rate.

std_msgs/Header header

uint8 NEUTRAL=0    # preshaping to the selected grasp's starting pose; hand open
uint8 CLOSING=1    # closing at fixed speed until an open signal or contact
uint8 HOLD=2       # holding the object with just enough force against slip
uint8 EXTEND=3     # opening wider than the preshape, for larger objects
uint8 SQUEEZE=4    # force under direct control, proportional to |H|
uint8 OPENING=5    # releasing and returning to the preshape

# One of the constants above, and its name ("Neutral", "Closing", ...).
uint8 state
string state_name

# The state before the last transition.
uint8 previous_state

# The grasp the hand is preshaped for (name from config/grasps.yaml), "" if none.
string grasp

# [s] time since the last transition.
float64 time_in_state

# Last accepted hand signal H, dimensionless in [-1, 1].
float64 hand_input

# [N m] commanded flexion torque of each actuator, in the order of actuator_names.
string[] actuator_names
float64[] actuator_torque

# Digits (actuator names) currently in contact with an object.
string[] digits_in_contact

# True while no sensing vector has arrived within the input timeout: no new motion is
# started and the current grip is kept.
bool input_timed_out

# True while no joint state has arrived from the hand within the state timeout (or none
# yet): the closing digits' torques are held, no contact is decided, the wrist is stopped.
bool hand_state_stale

# True while the latest sensing vectors came too late to act on: their EMG window ended
# more than the controller's stale_after before they arrived (a stalled node's backlog),
# or they are stamped on another clock. They are not acted on, as if none had come.
bool input_stale
