#!/usr/bin/env bash
# Runs every benchmark in bench/ and prints its figures (make bench).
set -uo pipefail
cd "$(dirname "$0")"
status=0
for b in *.py; do
  echo "=== bench/$b"
  python "$b" || status=1
done
exit $status
