# Parameters of the emg_source node (synthetic forearm). Units in brackets;
# docs/parameters.md lists every parameter with its accepted range.
emg_source:
  ros__parameters:
    channels: 8                       # [1]
    sample_rate: 1000.0               # [Hz]
    chunk_duration: 0.025             # [s] the features' window increment: windows end with chunks
    intent_source: scenario           # scenario | topic
    scenario_file: ""                 # "" = config/scenario_demo.yaml
    start_delay: 0.0                  # [s]
    wait_for_subscribers: 1           # [1] scenario starts when this many listen
    wait_for_topics: [""]             # "topic:count" subscriptions to wait for
    exit_when_done: false
    powerline_frequency: 50.0         # [Hz]
    powerline_amplitude: 2.0e-05      # [V]
    ecg_amplitude: 4.0e-05            # [V]
    motion_artifact_rate: 0.2         # [1/s]
    baseline_wander_amplitude: 0.0001 # [V]
    amplifier_noise: 3.0e-06          # [V]
    electrode_shift_deg: 0.0          # [deg]
    gain_spread: 0.1                  # [1]
    subject_seed: 1
    session_seed: 1
    noise_seed: 0                     # 0: the session's own realisation of the signal
    frame_id: emg_armband
