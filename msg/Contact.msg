# One contact between two bodies, from the viscoelastic contact model
# (Peerdeman et al., Section III) or from Bullet's own contact.

# Bodies in contact: a link of the hand model (e.g. "index_distal") or an object
# ("object", "table").
string body_a
string body_b

# [m] closest points on body a and on body b, world frame.
geometry_msgs/Point position_a
geometry_msgs/Point position_b

# Unit normal, world frame, pointing from body a towards body b.
geometry_msgs/Vector3 normal

# [m] Δ, signed distance between the closest points along the normal: positive apart,
# negative when the bodies interpenetrate. Contact begins at its zero crossing.
float64 delta

# [N] magnitude of the normal force (spring and damper along the normal), >= 0.
float64 normal_force

# [N] total force (normal plus friction) applied to body b at position_b, world frame;
# body a receives its opposite at position_a.
geometry_msgs/Vector3 force
