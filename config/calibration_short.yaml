# A short calibration, under a minute (59 s: every class twice, at one level, 1.5 s
# each), beside the full 6-minute protocol of config/calibration.yaml, whose settings it
# shares but for the protocol: emg-calibrate --config config/calibration_short.yaml.
forearm:                       # ForearmConfig fields; anything not given is the default
  channels: 8
  sample_rate: 1000.0
  session_seed: 1
heldout_forearm:               # the evaluation session: other noise and gains, shifted ring
  channels: 8
  sample_rate: 1000.0
  session_seed: 2
  electrode_shift_deg: 10.0
classes: [rest, hand_open, hand_close, wrist_pronation, wrist_supination, wrist_flexion,
          wrist_extension, select_lateral, select_tripod, select_power, select_spherical,
          select_pinch, select_hook, select_point]
protocol:
  repetitions: 2               # of every class: the second is held out
  levels: [0.5]                # contraction level
  hold: 1.5                    # [s] each class held
  rest: 0.75                   # [s] rest between holds
  heldout_repetitions: 1
acceptance:
  min_accuracy: 0.8            # [1] held-out accuracy below which a calibration is refused
pipeline:                      # as the live emg_features node (config/emg_features.yaml)
  window_length: 0.2
  window_increment: 0.025
  features: hudgins_rms
training:
  shrinkage: auto              # LDA shrinkage: auto (Ledoit-Wolf), none, or 0..1
  feature_transform: log       # log of the amplitude features (MAV, RMS, WL)
  transition_exclusion: 0.3    # [s] windows starting this soon after a cue change are left out
  shift_augmentation: [-0.2, 0.0, 0.2]   # fractions of the electrode spacing (ring only)
adaptation:                    # a new day's short session (emg-calibrate --adapt, emg-train adapt)
  sync_gesture: wrist_extension  # the synchronisation gesture (emg-calibrate --adapt --sync)
  hold: 2.0                    # [s] each gesture held once
  rest: 1.0                    # [s] rest after each
  level: 0.5                   # contraction level
  prior_windows: 20            # [windows] a stored class mean counts as
  prior_windows_covariance: 400  # [windows] the stored within-class covariance counts as
