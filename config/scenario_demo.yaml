# The main job's scripted user intent (Peerdeman et al., Section IV): select the lateral
# grasp, close it on the test object, hold, open; then the tripod grasp likewise.
# Durations in seconds, levels are contraction levels (0..1).
name: lateral_then_tripod
loop: false
steps:
  - {intent: rest, level: 0.0, duration: 1.0}
  - {intent: select_lateral, level: 0.6, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.0}
  - {intent: hand_close, level: 0.6, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 2.5}
  - {intent: hand_open, level: 0.6, duration: 0.8}
  - {intent: rest, level: 0.0, duration: 1.5}
  - {intent: select_tripod, level: 0.6, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 1.0}
  - {intent: hand_close, level: 0.6, duration: 0.6}
  - {intent: rest, level: 0.0, duration: 2.5}
  - {intent: hand_open, level: 0.6, duration: 0.8}
  - {intent: rest, level: 0.0, duration: 1.5}
