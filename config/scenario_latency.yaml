# Scenario of bench/latency.py: a grasp, then repeated close / open signals.
name: latency
loop: false
steps:
  - {intent: rest, level: 0.0, duration: 1.0}
  - {intent: select_power, level: 0.6, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.0}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.2}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.2}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.2}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.2}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.2}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.2}
  - {intent: hand_close, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.2}
  - {intent: hand_open, level: 0.7, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.2}
