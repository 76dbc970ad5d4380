# Commands from the grasp controller to the hand (simulated or real).
# Topic /hand/actuator_command, at the controller's fixed rate. hand_sim keeps only the
# newest command (a command is superseded by the next): send in one command everything
# that must take effect together; names a command leaves out keep their last value.

std_msgs/Header header

# Underactuated flexion actuators, one per digit ("thumb", "index", "middle", "ring",
# "little"): each drives its digit's flexion joints through the bond graph of the
# underactuation model.
string[] actuator_names

# [N m] actuator torque (the modulated effort source of the bond graph), in the order of
# actuator_names: positive flexes the digit, negative extends it.
float64[] actuator_torque

# Directly driven joints (preshape joints such as thumb opposition and finger abduction,
# and the wrist), by joint name of the hand model (sensor_msgs/JointState names).
string[] joint_names

uint8 MODE_POSITION=0   # drive to joint_positions[i], at most |joint_velocities[i]| fast
uint8 MODE_VELOCITY=1   # move at joint_velocities[i]; joint_positions[i] is ignored
uint8[] joint_modes

# [rad] target angle of each directly driven joint (MODE_POSITION).
float64[] joint_positions

# [rad/s] velocity (MODE_VELOCITY) or speed limit (MODE_POSITION; 0 means no limit).
float64[] joint_velocities
