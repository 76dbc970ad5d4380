"""Grasp trials and their metrics: the simulator as an instrument (pure Python)."""
