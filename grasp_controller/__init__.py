"""The grasp state machine of Peerdeman et al. Fig. 3, preshaping and torques (pure Python
core)."""
