#!/usr/bin/env bash
# Installs every Debian 12 package Kestrel needs to build, run and test (see docs/ and ../shared/STACK.md).
# Idempotent: when everything is already installed it only checks and returns in about a second.
set -euo pipefail

packages=(
  # build
  cmake ninja-build g++ pkg-config
  # GUI (Qt 5.15) and alarm sounds
  qtbase5-dev libqt5opengl5-dev qtmultimedia5-dev libqt5svg5-dev
  # 3D view (VTK 9.1 built against Qt 5)
  libvtk9-dev libvtk9-qt-dev
  # vision and math
  libopencv-dev libeigen3-dev
  # camera (aravis-0.8.pc requires libusb but does not pull it in)
  libaravis-dev aravis-tools libusb-1.0-0-dev
  # Wiimote over HID, joysticks
  libhidapi-dev libsdl2-dev
  # link security, config
  libsodium-dev libyaml-cpp-dev nlohmann-json3-dev
  # tests and benchmarks, GUI tests under Xvfb with software OpenGL
  libgtest-dev libgmock-dev libbenchmark-dev xvfb xauth libgl1-mesa-dri
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
