# Scenario of bench/latency.py: a grasp, then 12 close / open signal pairs. Each rest
# lasts 1.211 s, so that cue k falls 11 k ms (modulo the features' 25 ms window
# increment) later on the window grid than the first: the 24 cues sample the phases
# of that grid, on which the delay to the deciding window depends.
name: latency
loop: false
steps:
  - {intent: rest, level: 0.0, duration: 1.0}
  - {intent: select_power, level: 0.6, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.0}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.211}
