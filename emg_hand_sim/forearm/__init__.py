"""The forearm: synthetic surface EMG, scripted intent scenarios and recordings."""
