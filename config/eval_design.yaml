# A sweep of two hand-design factors, the tendon's moment arms and the joints' stiffness
# (each a factor on the digits' default bond graphs), on the paper's two grasps, lateral
# and tripod, on the box, for two users (hand-eval; docs/evaluation.md).
name: design
design: grid
repetitions: 1
seed: 100
factors:
  grasp: [lateral, tripod]
  moment_arm_scale: [0.8, 1.0, 1.25]
  stiffness_scale: [0.5, 1.0, 2.0]
  pose_offset: 0.003                 # [m] uniform per axis
  subject_seed: [1, 2]
objects_for:
  lateral: [box]
  tripod: [box]
objects:                             # sizes are half extents [m]
  box: {shape: box, size: [0.02, 0.025, 0.015], position: [0.065, 0.0, 0.028]}
