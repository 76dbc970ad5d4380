# The grasp library (grasp_controller). Joint targets in rad (hand-model joint names),
# actuator torques in N m (actuators: thumb, index, middle, ring, little), delays in s.
# Each grasp: its preshape (directly driven joints), the digits held flexed in the
# preshape, the actuators that close (with their relative timing) and the hold torque: the
# grip each closing actuator adds in Hold to the torque that holds its digit's springs at
# the digit's posture (the controller computes that from the digit's bond graph).
lateral:
  # Peerdeman et al., Section IV: minimal thumb opposition, all fingers fully flexed; the
  # thumb closes onto the object held against the side of the index finger.
  preshape: {thumb_cmc_abd: 0.15, thumb_mcp_abd: 0.0, index_mcp_abd: 0.0,
             middle_mcp_abd: 0.0, ring_mcp_abd: 0.0, little_mcp_abd: 0.0}
  flexed: [index, middle, ring, little]
  closing: {thumb: 0.0}
  hold_torque: 0.05
tripod:
  # Section IV: little and ring fully flexed, index and middle abducted, thumb opposed to
  # index and middle; thumb, index and middle close.
  preshape: {thumb_cmc_abd: 1.1, thumb_mcp_abd: 0.0, index_mcp_abd: 0.2,
             middle_mcp_abd: 0.1, ring_mcp_abd: 0.0, little_mcp_abd: 0.0}
  flexed: [ring, little]
  closing: {thumb: 0.0, index: 0.05, middle: 0.05}
  hold_torque: 0.05
power:
  # Cylindrical power grasp: thumb opposed wide, all digits wrap, fingers lead the thumb.
  preshape: {thumb_cmc_abd: 0.9, thumb_mcp_abd: 0.0, index_mcp_abd: 0.0,
             middle_mcp_abd: 0.0, ring_mcp_abd: 0.0, little_mcp_abd: 0.0}
  flexed: []
  closing: {index: 0.0, middle: 0.0, ring: 0.02, little: 0.04, thumb: 0.15}
  hold_torque: 0.08
spherical:
  # Fingers spread around a ball, thumb opposed.
  preshape: {thumb_cmc_abd: 1.0, thumb_mcp_abd: 0.0, index_mcp_abd: 0.25,
             middle_mcp_abd: 0.05, ring_mcp_abd: -0.15, little_mcp_abd: -0.3}
  flexed: []
  closing: {index: 0.0, middle: 0.0, ring: 0.0, little: 0.0, thumb: 0.1}
  hold_torque: 0.06
pinch:
  # Fine (tip) pinch: thumb tip to index tip, the other fingers tucked.
  preshape: {thumb_cmc_abd: 1.2, thumb_mcp_abd: 0.1, index_mcp_abd: 0.1,
             middle_mcp_abd: 0.0, ring_mcp_abd: 0.0, little_mcp_abd: 0.0}
  flexed: [middle, ring, little]
  closing: {thumb: 0.0, index: 0.0}
  hold_torque: 0.03
hook:
  # Hook (carrying a bag handle): the four fingers curl, the thumb stays out of the way.
  preshape: {thumb_cmc_abd: 0.0, thumb_mcp_abd: 0.0, index_mcp_abd: 0.0,
             middle_mcp_abd: 0.0, ring_mcp_abd: 0.0, little_mcp_abd: 0.0}
  flexed: []
  closing: {index: 0.0, middle: 0.0, ring: 0.0, little: 0.0}
  hold_torque: 0.07
point:
  # Index point (keyboard, buttons): middle, ring and little flexed, the index stays
  # extended; closing brings the thumb down onto the flexed fingers (or what they hold).
  preshape: {thumb_cmc_abd: 0.6, thumb_mcp_abd: 0.0, index_mcp_abd: 0.0,
             middle_mcp_abd: 0.0, ring_mcp_abd: 0.0, little_mcp_abd: 0.0}
  flexed: [middle, ring, little]
  closing: {thumb: 0.0}
  hold_torque: 0.03
