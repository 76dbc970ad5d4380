# Parameters of the emg_brainflow node (a BrainFlow board on /emg/raw). Units in
# brackets; docs/parameters.md lists every parameter with its accepted range.
emg_brainflow:
  ros__parameters:
    board_id: -1                      # BrainFlow's BoardIds: -1 synthetic, -3 playback
    serial_port: ""                   # e.g. /dev/ttyUSB0
    mac_address: ""
    serial_number: ""
    file: ""                          # the file a playback board (-3) plays
    master_board: -1                  # the board a playback file came from
    timeout: 0                        # [s] 0: the board's default
    other_info: ""
    channels: [-1]                    # rows of BrainFlow's data; [-1]: its EMG channels
    scale: 1.0e-06                    # [V] per unit: BrainFlow gives EXG in microvolts
    chunk_duration: 0.025             # [s]
    counter_modulus: 256              # where the package counter wraps
    stall_timeout: 1.0                # [s] silent this long: stopped streaming
    reconnect_period: 2.0             # [s]
    frame_id: emg_brainflow
