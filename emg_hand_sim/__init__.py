"""Synthetic forearm, biomechanical hand model and their simulation (pure Python core)."""
