# The Box and Block Test (hand-eval; docs/evaluation.md): the standard box (53.7 x 25.4 x
# 8.5 cm, a partition 15.2 cm high) on the table, 2.5 cm blocks taken one at a time from
# the near compartment, lifted over the partition and dropped into the far one for a
# minute; the score is the number moved. The grasps that lift a block from the table,
# for two users.
name: blocks
task: box_and_blocks
design: grid
repetitions: 1
seed: 0
factors:
  grasp: [tripod, pinch]
  pose_offset: 0.003                 # [m] each block's offset in x and y, uniform
  subject_seed: [1, 2]
approaches:                          # as in config/eval_tasks.yaml, for the 2.5 cm block
  tripod: {roll: 180, at: [0.08, 0.043, 0.028]}
  pinch: {roll: 180, at: [0.08, 0.043, 0.028]}
