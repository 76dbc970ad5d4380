"""The simulator: the hand on PyBullet, actuated by its bond graphs, with the paper's
contact model (numpy reference and compiled kernel behind one signature)."""
