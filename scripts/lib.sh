# Shared by scripts/test and scripts/demo: install what is missing, configure, build.
# shellcheck shell=bash
set -euo pipefail

IKINQP_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
IKINQP_BUILD=${IKINQP_BUILD:-$IKINQP_ROOT/build}

# Debian 12 packages the build, the tests and the demo need.
IKINQP_PACKAGES=(
  cmake g++ make pkg-config
  liblcm-dev liblcm-bin liblcm-java libglib2.0-dev default-jdk-headless
  libeigen3-dev liburdfdom-dev libccd-dev libmujoco-dev libqhull-dev
  libgtest-dev libbenchmark-dev libyaml-cpp-dev libsystemd-dev
  libglfw3-dev xvfb xauth python3-matplotlib
  iproute2 util-linux systemd
)

ikinqp_install_missing() {
  local missing=()
  for p in "${IKINQP_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    echo "Missing Debian packages: ${missing[*]}" >&2
    echo "Run as root, or: sudo apt-get update && sudo apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
  echo "Installing: ${missing[*]}"
  apt-get update -q
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
}

ikinqp_build() {
  if [ ! -f "$IKINQP_BUILD/CMakeCache.txt" ]; then
    cmake -S "$IKINQP_ROOT" -B "$IKINQP_BUILD" -DCMAKE_BUILD_TYPE=Release -DIKINQP_WERROR=ON
  fi
  cmake --build "$IKINQP_BUILD" -j "$(nproc)"
}
