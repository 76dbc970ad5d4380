# The tasks a person does (hand-eval; docs/evaluation.md), for two users each.
#
# Pick and place from the table: the arm carries the hand to the object as the grasp's
# approach takes it, the user selects the grasp and closes the hand, the arm lifts the
# object 10 cm, carries it 20 cm and puts it down, the user opens the hand and the arm
# withdraws. Every grasp of the library on the objects that suit it.
#
# The Box and Block Test: the standard box (53.7 x 25.4 x 8.5 cm, a partition 15.2 cm
# high) on the table, 2.5 cm blocks taken one at a time from the near compartment, lifted
# over the partition and dropped into the far one for a minute; the score is the number
# moved. The grasps that lift a block from the table.
name: tasks
design: grid
repetitions: 1
seed: 0
parts:
  - task: pick_and_place
    factors:
      grasp: [lateral, tripod, pinch, point, power, hook, spherical]
      pose_offset: 0.003                 # [m] uniform in x and y on the table
      subject_seed: [1, 2]
    objects_for:
      lateral: [box]
      tripod: [box, small_box]
      pinch: [box, small_box]
      point: [box]
      power: [bar, thick_bar]
      hook: [bar]
      spherical: [bar, sphere]
    objects:                             # as each stands on the table: half extents along the
      #                                    world's x, y, z (boxes) or the radius [m]
      box: {shape: box, size: [0.02, 0.025, 0.015], mass: 0.05}
      small_box: {shape: box, size: [0.015, 0.015, 0.012], mass: 0.05}
      bar: {shape: box, size: [0.012, 0.012, 0.045], mass: 0.05}        # standing, 9 cm tall
      thick_bar: {shape: box, size: [0.016, 0.016, 0.045], mass: 0.05}
      sphere: {shape: sphere, size: [0.025], mass: 0.05}
    approaches:                          # roll [deg] of the forearm from palm up (180: palm
      #                                    down, 90: palm to the side, thumb up), pitch [deg]
      #                                    of the fingers down, the object's centre against
      #                                    the mounted hand [m] (x along the fingers, y to the
      #                                    thumb, z palmar); found by trying (docs/evaluation.md)
      lateral: {roll: 180, at: [0.065, 0.0, 0.028]}
      point: {roll: 180, at: [0.065, 0.0, 0.028]}
      tripod: {roll: 180, at: [0.08, 0.035, 0.03]}
      tripod:small_box: {roll: 180, at: [0.08, 0.035, 0.028]}
      pinch: {roll: 180, at: [0.08, 0.035, 0.03]}
      pinch:small_box: {roll: 180, at: [0.08, 0.035, 0.028]}
      power:bar: {roll: 90, at: [0.095, 0.0, 0.024]}
      power:thick_bar: {roll: 90, at: [0.095, 0.0, 0.028]}
      hook: {roll: 105.5, at: [0.101, 0.019, 0.026]}
      spherical:bar: {roll: 90, at: [0.095, 0.0, 0.024]}
      spherical: {roll: 180, at: [0.07, 0.0, 0.04]}
  - task: box_and_blocks
    factors:
      grasp: [tripod, pinch]
      pose_offset: 0.003             # [m] each block's offset in x and y, uniform
      subject_seed: [1, 2]
    approaches:                      # as for pick and place, for the 2.5 cm block
      tripod: {roll: 180, at: [0.08, 0.043, 0.028]}
      pinch: {roll: 180, at: [0.08, 0.043, 0.028]}
