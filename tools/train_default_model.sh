#!/usr/bin/env bash
# Retrains the shipped default model from config/calibration.yaml (deterministic: the
# synthetic sessions are seeded). test/test_classifier.py checks it is up to date.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}" python -m emg_classifier.train_cli synthetic \
  --config config/calibration.yaml --out config/default_model.json
