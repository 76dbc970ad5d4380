#!/usr/bin/env bash
# Creates (or reuses) the reference environment with LibEMG, used only by the tests and
# benchmarks that check our features against it. LibEMG 2.0.3 pins numpy<2 and pulls in
# about 60 packages, so it stays out of the runtime environment. Prints its python.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
REF="${MYO_HAND_REF_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/myo_hand/ref-venv-$(printf %s "$ROOT" | sha256sum | cut -c1-10)}"
want="$(sha256sum "$ROOT/requirements-ref.txt" | cut -d' ' -f1)"
if [ ! -x "$REF/bin/python" ] || [ "$(cat "$REF/.requirements.sha256" 2>/dev/null)" != "$want" ]; then
  echo "[ref_env] creating LibEMG reference environment $REF" >&2
  mkdir -p "$(dirname "$REF")"
  python3 -m venv "$REF"
  if ! "$REF/bin/python" -m pip install --quiet --disable-pip-version-check \
      -r "$ROOT/requirements-ref.txt" > "$REF.install.log" 2>&1; then
    cat "$REF.install.log" >&2
    exit 1
  fi
  echo "$want" > "$REF/.requirements.sha256"
fi
echo "$REF/bin/python"
