# Parameters of the emg_classifier node (LDA -> sensing vector).
emg_classifier:
  ros__parameters:
    model_file: ""              # "" = config/default_model.json
    vote_window: 1              # [1] majority vote over this many decisions
    rejection_threshold: 0.6    # [1] posterior below which the decision is rejected
    grasp_confirm: 8            # [1] consecutive decisions to change the grasp (200 ms)
    initial_grasp: ""
    stale_after: 0.25           # [s] a features window older than this by its EMG is not classified
    mismatch_stop: 40           # [1] features messages in a row that never matched the model: stop (exit 2)
