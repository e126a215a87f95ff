# Shared by scripts/test and scripts/demo: install what is missing, configure, build.
# shellcheck shell=bash
set -euo pipefail

IKINQP_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
IKINQP_BUILD=${IKINQP_BUILD:-$IKINQP_ROOT/build}
# The sanitizer build (scripts/test --sanitize, cmake/Sanitizers.cmake) has a folder of its own.
IKINQP_BUILD_ASAN=${IKINQP_BUILD_ASAN:-$IKINQP_ROOT/build-asan}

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

# The receive buffers the shipped LCM URLs ask for (systemd/60-ikinqp.conf, installed to
# lib/sysctl.d): net.core.rmem_max is the machine's own (a network namespace cannot set it), so it
# is raised here, as root, when lower; otherwise lcm-logger drops packets of fast runs.
ikinqp_receive_buffers() {
  local conf=$IKINQP_ROOT/systemd/60-ikinqp.conf want have
  want=$(awk -F' *= *' '$1 == "net.core.rmem_max" { print $2 }' "$conf")
  have=$(cat /proc/sys/net/core/rmem_max)
  [ "$have" -ge "$want" ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    echo "net.core.rmem_max is $have, below $want: logs of fast runs may lose packets" >&2
    echo "(as root: sysctl -p $conf)" >&2
    return 0
  fi
  echo "Raising net.core.rmem_max from $have to $want ($conf)"
  sysctl -q -p "$conf"
}

ikinqp_build() {
  if [ ! -f "$IKINQP_BUILD/CMakeCache.txt" ]; then
    cmake -S "$IKINQP_ROOT" -B "$IKINQP_BUILD" -DCMAKE_BUILD_TYPE=Release -DIKINQP_WERROR=ON
  fi
  cmake --build "$IKINQP_BUILD" -j "$(nproc)"
}

# ASan + UBSan build (RelWithDebInfo) into build-asan/. Not -Werror: the normal build enforces
# the warnings, and instrumented code changes what GCC's flow analysis warns about.
ikinqp_build_sanitized() {
  if [ ! -f "$IKINQP_BUILD_ASAN/CMakeCache.txt" ]; then
    local launcher=()
    if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
    cmake -S "$IKINQP_ROOT" -B "$IKINQP_BUILD_ASAN" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DIKINQP_SANITIZE=ON "${launcher[@]}"
  fi
  cmake --build "$IKINQP_BUILD_ASAN" -j "$(nproc)"
}

# Runtime options of the sanitizers, for every test and every process a test starts. A report
# stops its process with status 86 (the same for ASan, LSan and UBSan, and unlike any status of
# ours, so a script can tell it from a test's own failure); netns-run fails a test whose service
# ended so. Leaks are checked: the daemon and the sim end cleanly on SIGTERM/SIGINT, so
# LeakSanitizer runs at their exit (a process killed by a signal it does not handle is not).
# detect_stack_use_after_return: references to locals that outlive them (about 1.6x the time).
ikinqp_sanitizer_env() {
  local common=halt_on_error=1:exitcode=86
  export ASAN_OPTIONS=$common:detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:strict_string_checks=1
  export UBSAN_OPTIONS=$common:print_stacktrace=1:report_error_type=1
  export LSAN_OPTIONS=report_objects=1
}
