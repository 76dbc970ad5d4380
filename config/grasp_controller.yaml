# Parameters of the grasp_controller node (Fig. 3 state machine, grasps, torques).
grasp_controller:
  ros__parameters:
    grasp_file: ""            # "" = config/grasps.yaml
    rate: 100.0               # [Hz] actuator commands
    state_rate: 2.0           # [Hz] controller state (also on every change)
    threshold: 0.1            # [1] |H| below which there is no signal
    closing_speed: 2.0        # [rad/s]
    closing_gain: 0.1         # [N m/rad]
    max_torque: 0.15          # [N m]
    flexed_torque: 0.15       # [N m] (at most max_torque)
    flexing_rate: 0.15        # [N m/s] the flexed digits' torque rises to flexed_torque
    preshape_speed: 2.0       # [rad/s]
    contact_force: 0.01       # [N]
    slip_speed: 0.01          # [m/s]
    slip_gain: 0.05           # [N m/s]
    max_wrist_speed: 1.5      # [rad/s]
    stale_after: 0.25         # [s] a sensing vector older than this by its EMG is not acted on
    input_timeout: 0.5        # [s]
    state_timeout: 0.1        # [s]
    clock_timeout: 0.5        # [s] of steady time: the clock still this long is said
    resume_file: ""           # empty: $ROS_HOME/myo_hand/<node>.domain<ROS_DOMAIN_ID>.resume.json
    resume_timeout: 30.0      # [s] of wall clock: an older saved grip is not resumed
