"""The system: one runner for node graphs (main job, benchmarks, tests), the main job,
its figures and pictures."""
