# Every grasp of the library on objects that suit it, in two masses and with a random
# offset of the object's pose, for three users (hand-eval; docs/evaluation.md).
name: grasps
design: grid
repetitions: 1
seed: 0
factors:
  grasp: [lateral, tripod, pinch, point, power, hook, spherical]
  mass: [0.03, 0.08]
  pose_offset: 0.003                 # [m] uniform per axis
  subject_seed: [1, 2, 3]
objects_for:
  lateral: [box]
  tripod: [box, small_box]
  pinch: [box, small_box]
  point: [box]
  power: [bar, thick_bar]
  hook: [bar]
  spherical: [bar, sphere]
objects:                             # sizes are half extents (boxes) or radii [m]
  box: {shape: box, size: [0.02, 0.025, 0.015], position: [0.065, 0.0, 0.028]}
  small_box: {shape: box, size: [0.015, 0.015, 0.012], position: [0.07, 0.0, 0.025]}
  bar: {shape: box, size: [0.012, 0.045, 0.012], position: [0.075, 0.0, 0.024]}
  thick_bar: {shape: box, size: [0.016, 0.045, 0.016], position: [0.075, 0.0, 0.028]}
  sphere: {shape: sphere, size: [0.025], position: [0.07, 0.0, 0.04]}
