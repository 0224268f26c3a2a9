#!/usr/bin/env bash
# The main job: installs the dependencies, builds, and runs the agent in the digital twin of a boiler
# (resources/worlds/boiler.yaml) with the OCU attached. With a display the OCU opens its window
# (the Take off button, then the keyboard); without one it flies the scripted inspection
# resources/missions/boiler_demo.yaml through the OCU headless and prints a summary.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build"

"$root/packaging/install-deps.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKESTREL_BUILD_OCU=ON -DKESTREL_BUILD_TESTS=OFF -DKESTREL_SANITIZE=OFF >/dev/null
cmake --build "$build" --target kestrel-agent kestrel-ocu

key="${KESTREL_KEY:-$HOME/.config/kestrel/link.key}"
port="${KESTREL_PORT:-47800}"
world="${KESTREL_WORLD:-boiler}"
mission="${KESTREL_MISSION:-$root/resources/missions/boiler_demo.yaml}"
if [ ! -f "$key" ]; then
  mkdir -p "$(dirname "$key")"
  "$build/agent/kestrel-agent" keygen "$key"
fi

# With a window, the inspection camera too: the OCU's inspection window shows its streams.
camera=()
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && [ "${KESTREL_HEADLESS:-0}" != 1 ]; then
  camera=(--camera)
fi
"$build/agent/kestrel-agent" --sim "$world" --port "$port" --key "$key" "${camera[@]}" &
agent_pid=$!
trap 'kill "$agent_pid" 2>/dev/null; wait "$agent_pid" 2>/dev/null || true' EXIT

if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && [ "${KESTREL_HEADLESS:-0}" != 1 ]; then
  "$build/ocu/kestrel-ocu" --host 127.0.0.1 --port "$port" --key "$key"
else
  echo "demo: no display, flying the scripted mission headless"
  "$build/ocu/kestrel-ocu" --headless --mission "$mission" \
    --host 127.0.0.1 --port "$port" --key "$key"
fi
