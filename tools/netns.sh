#!/usr/bin/env bash
# Runs the given command in a network namespace of its own with only loopback up, where
# the system permits it (root, or unprivileged user namespaces), so that nothing the
# command starts can send traffic beyond 127.0.0.1 / ::1; elsewhere runs it as it is.
# Says which on stderr. Used by `make test` and `make faults` after the set-up (pip and
# colcon need the registries, so tools/bootstrap.sh runs before this).
#
#   tools/netns.sh <command> [args...]
set -euo pipefail
if [ "${MYO_HAND_NETNS:-}" = 1 ] || [ "${MYO_HAND_NO_NETNS:-0}" = 1 ]; then
  exec "$@"                      # already inside, or not wanted
fi
if command -v unshare > /dev/null && command -v ip > /dev/null \
    && unshare -n true 2> /dev/null; then
  echo "[netns] running in a network namespace with only loopback up" >&2
  exec unshare -n env MYO_HAND_NETNS=1 bash -c 'ip link set lo up && exec "$@"' netns "$@"
fi
echo "[netns] network namespaces are not permitted here: running with the host's network" >&2
exec "$@"
