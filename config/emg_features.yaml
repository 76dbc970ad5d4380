# Parameters of the emg_features node (filters, windows, features).
emg_features:
  ros__parameters:
    window_length: 0.2        # [s]
    window_increment: 0.025   # [s]
    highpass: 20.0            # [Hz]
    lowpass: 450.0            # [Hz]
    notch: 50.0               # [Hz]
    notch_q: 30.0             # [1]
    filter_order: 4           # [1]
    features: hudgins_rms     # hudgins | hudgins_rms | td_spectral | all | "MAV,WL,..."
    zc_threshold: 0.0         # [V]
    ssc_threshold: 0.0        # [V^2]
    wavelet: db4
    wavelet_level: 0          # 0 = deepest the window allows
    max_gap: 2.0              # [s] longer jumps of stamp or sequence are rejected
    owner: ""                 # the raw EMG source to take; "" = the first heard
    owner_timeout: 1.0        # [s] the owner silent this long: the next source takes over
    restart_chunks: 4         # [1] consistent rejected chunks in a row: a new stream
