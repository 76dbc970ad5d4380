# The sensing vector of Peerdeman et al., Section II: the classifier's reading of the
# user's intent, the only input of the grasp controller. Topic /sensing_vector, one
# message per EMG features message.

# stamp: copied from the features message it was computed from (end of its EMG window),
#        so that delays can be measured from the EMG sample that caused a decision.
std_msgs/Header header

# Intended grasp type: a grasp name from config/grasps.yaml; persists until another
# grasp is selected. Empty string: no grasp selected yet.
string grasp

# H, hand opening/closing, dimensionless in [-1, 1]: negative opens, positive closes,
# 0 at rest; |H| is the force or speed as a fraction of the maximum.
float64 hand

# Wrist rotation, dimensionless in [-1, 1]: positive pronation, negative supination;
# magnitude the speed as a fraction of the maximum wrist speed.
float64 wrist_rotation

# Wrist flexion, dimensionless in [-1, 1]: positive flexion, negative extension;
# magnitude the speed as a fraction of the maximum wrist speed.
float64 wrist_flexion

# The motion class behind this vector (a UserIntent class name) after majority voting
# and rejection; "rest" when the decision was rejected.
string decision

# [1] posterior probability of `decision` (0 to 1); below the rejection threshold the
# decision is rejected and no motion is commanded.
float64 confidence

# True when the posterior was below the rejection threshold.
bool rejected
