#!/usr/bin/env bash
# Creates (or reuses) the local virtual environment, builds the package with colcon and
# runs the given command in the resulting environment, with localhost-only DDS discovery.
#
#   tools/bootstrap.sh <command> [args...]
#
# Used by the Makefile (make demo / make test / make bench) and by .ci/run.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The venv must lie outside the source tree: CMake refuses exported include directories
# (numpy's headers, for the generated message code) that lie inside the package source.
VENV="${MYO_HAND_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/myo_hand/venv-$(printf %s "$ROOT" | sha256sum | cut -c1-10)}"
PYTHON="${PYTHON:-python3}"

# Never let DDS discovery leave this machine; a domain of our own unless told otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( ($$ % 90) + 5 ))}"
# Fast DDS over UDP on loopback, without its shared memory transport, after which a node
# restarted after a crash at times receives nothing (docs/faults.md).
export FASTDDS_BUILTIN_TRANSPORTS="${FASTDDS_BUILTIN_TRANSPORTS:-UDPv4}"
export MPLBACKEND=Agg

log() { echo "[bootstrap] $*" >&2; }

# 1. Virtual environment, reinstalled only when a requirements file changes.
stamp="$VENV/.requirements.sha256"
want="$(cat "$ROOT"/requirements.txt "$ROOT"/requirements-test.txt | sha256sum | cut -d' ' -f1)"
if [ ! -x "$VENV/bin/python" ]; then
  log "creating virtual environment $VENV"
  mkdir -p "$(dirname "$VENV")"
  "$PYTHON" -m venv "$VENV"
fi
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  log "installing requirements into $VENV"
  if ! "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
      -r "$ROOT/requirements.txt" -r "$ROOT/requirements-test.txt" > "$VENV.install.log" 2>&1
  then
    cat "$VENV.install.log" >&2
    log "pip install failed"
    exit 1
  fi
  echo "$want" > "$stamp"
fi

# shellcheck disable=SC1091
. "$VENV/bin/activate"

# 2. colcon build of the package (messages, Python packages, executables).
export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
cd "$ROOT"
if [ "${MYO_HAND_SKIP_BUILD:-0}" != 1 ]; then
  log "colcon build"
  mkdir -p "$ROOT/log"
  if ! colcon --log-base "$ROOT/log" build --base-paths "$ROOT" \
        --build-base "$ROOT/build" --install-base "$ROOT/install" \
        --cmake-args -DPython3_EXECUTABLE="$VIRTUAL_ENV/bin/python" -DBUILD_TESTING=OFF \
        --event-handlers console_direct- > "$ROOT/log/colcon-build.txt" 2>&1 \
        && [ -f "$ROOT/install/setup.bash" ]; then
    cat "$ROOT/log/colcon-build.txt" >&2
    log "colcon build failed"
    exit 1
  fi
fi
# colcon's setup scripts read unset variables.
set +u
# shellcheck disable=SC1091
. "$ROOT/install/setup.bash"
set -u
# The package's commands by name (emg-train, hand-eval, hand-render, bag-recover, and the
# nodes), as `ros2 run myo_hand <command>` runs them on a ROS install.
export PATH="$ROOT/install/myo_hand/lib/myo_hand:$PATH"

# The ROS wheels re-execute every Python once to set LD_LIBRARY_PATH; do it once here.
export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
# Same library path as ros_wheels_bootstrapper computes: <venv>/lib and the wheels' .libs.
ros_lib="$VIRTUAL_ENV/lib"
for d in "$VIRTUAL_ENV"/lib/python3*/site-packages/ros_*.libs; do
  [ -d "$d" ] && ros_lib="$ros_lib:$d"
done
export LD_LIBRARY_PATH="${ros_lib}${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"

# 3. numba compiles the simulator's kernels on first use (about 1.5 min here) and caches them
# beside the installed module: do it now, once, rather than in the first hand_sim started.
if [ "${MYO_HAND_SKIP_BUILD:-0}" != 1 ]; then
  if ! (cd / && python -c "from emg_hand_sim.simulator.simulation import HandSimulation
HandSimulation().close()" > /dev/null); then
    log "the installed simulator does not start"
    exit 1
  fi
fi

log "ROS_DOMAIN_ID=$ROS_DOMAIN_ID ROS_AUTOMATIC_DISCOVERY_RANGE=$ROS_AUTOMATIC_DISCOVERY_RANGE"
exec "$@"
