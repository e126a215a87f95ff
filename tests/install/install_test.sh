#!/usr/bin/env bash
# tests/install (see CMakeLists.txt): prefix | example | systemd | core. Paths from the
# environment ctest gives: CMAKE, CTEST, SOURCE_DIR, BUILD_DIR, WORK, BUILD_TYPE, LAUNCHER.
set -euo pipefail
mode=$1
prefix=$WORK/prefix
launcher=()
if [[ -n ${LAUNCHER:-} ]]; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER="$LAUNCHER"); fi
fail() { echo "FAIL: $*" >&2; exit 1; }

case $mode in
prefix)
  rm -rf "$prefix" && mkdir -p "$WORK"
  "$CMAKE" --install "$BUILD_DIR" --prefix "$prefix" >"$WORK.install.log" 2>&1 ||
    { cat "$WORK.install.log"; fail "cmake --install"; }
  for f in lib/cmake/ikinqp/ikinqpConfig.cmake lib/cmake/ikinqp/ikinqpConfigVersion.cmake \
      lib/cmake/ikinqp/ikinqpTargets.cmake lib/libikinqp_ctrl.a include/ikinqp/controller.h \
      include/ikinqp_common/scenario.h share/ikinqp/gen3/gen3.urdf \
      share/ikinqp/gen3/gen3_collision.yaml share/ikinqp/scenario2_sphere.yaml; do
    [[ -f $prefix/$f ]] || fail "not installed: $f"
  done
  # No installed header may include one that is not installed.
  for h in "$prefix"/include/ikinqp/*.h "$prefix"/include/ikinqp_common/*.h; do
    for inc in $(sed -n 's/^#include "\(.*\)".*/\1/p' "$h"); do
      [[ -f $prefix/include/$inc ]] || fail "$h includes $inc, which is not installed"
    done
  done
  if [[ -f $BUILD_DIR/tools/report/ikinqp-report ]]; then
    # Where the installed ikinqp-report looks for its plotting script.
    [[ -f $prefix/bin/../share/ikinqp/report_plots.py ]] || fail "report_plots.py not beside bin/"
    # The installed ikinqp-report runs the installed copy (an empty log still gets figures; its
    # exit status is about the log's gaps).
    : >"$WORK/empty.lcmlog"
    out=$("$prefix/bin/ikinqp-report" "$WORK/empty.lcmlog" --out "$WORK/empty.report" 2>&1) || :
    grep "^figures: " <<<"$out"
    grep -q "^figures: PNG .* $prefix/share/ikinqp/report_plots.py)" <<<"$out" ||
      fail "the installed ikinqp-report did not run the installed plotting script"
  fi
  if [[ -x $prefix/bin/ikinqp-waypoints ]]; then
    # An installed scenario finds the installed description by its relative path.
    "$prefix/bin/ikinqp-waypoints" --config "$prefix/share/ikinqp/scenario2_sphere.yaml" \
      --wall-clock --lcm-url memq:// --count 1 --duration 1 --append-all ||
      fail "the installed scenario does not load"
  fi
  echo "installed into $prefix"
  ;;
example)
  ex=$WORK/example
  "$CMAKE" -S "$SOURCE_DIR/examples" -B "$ex" -DCMAKE_PREFIX_PATH="$prefix" \
    -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" "${launcher[@]}" >"$ex.configure.log" 2>&1 ||
    { cat "$ex.configure.log"; fail "configure of examples/ against $prefix"; }
  grep -q "ikinqp_DIR:PATH=$prefix/lib/cmake/ikinqp" "$ex/CMakeCache.txt" ||
    fail "examples/ did not find the installed package"
  "$CMAKE" --build "$ex" -j2 || fail "build of examples/"
  out=$("$ex/reach_past_obstacle") || { rc=$?; echo "$out"; fail "the example exited $rc"; }
  echo "$out"
  grep -q '^REACHED .*CLEARANCE HELD$' <<<"$out" || fail "waypoint or clearance"
  ;;
systemd)
  units=("$prefix"/lib/systemd/system/ikinqp-daemon.service
    "$prefix"/lib/systemd/system/ikinqp-sim.service)
  grep -q "^ExecStart=$prefix/bin/ikinqp-daemon " "${units[0]}" || fail "ExecStart of the daemon"
  grep -q "^ExecStart=$prefix/bin/ikinqp-sim " "${units[1]}" || fail "ExecStart of the sim"
  if grep -n '@[A-Z_]*@' "${units[@]}"; then fail "unsubstituted variables"; fi
  # Every directive of the source units is kept (only the paths differ).
  for u in daemon sim; do
    diff <(grep -o '^[A-Za-z]*=' "$SOURCE_DIR/systemd/ikinqp-$u.service") \
      <(grep -o '^[A-Za-z]*=' "$prefix/lib/systemd/system/ikinqp-$u.service") ||
      fail "directives of ikinqp-$u.service"
  done
  out=$(systemd-analyze verify "${units[@]}" 2>&1) || { echo "$out"; fail "systemd-analyze verify"; }
  # verify exits 0 on some warnings: none is accepted.
  if [[ -n $out ]]; then echo "$out"; fail "systemd-analyze verify printed warnings"; fi
  echo "systemd-analyze verify: both units clean"
  # The receive buffers the shipped URLs ask for, where systemd-sysctl reads them.
  conf=$prefix/lib/sysctl.d/60-ikinqp.conf
  grep -q '^net.core.rmem_max = 4194304$' "$conf" || fail "$conf: net.core.rmem_max"
  ;;
core)
  core=$WORK/core
  # pkg-config sees libccd only; the CMake packages of the others are disabled: any lookup of
  # LCM, MuJoCo, GLFW or libsystemd would stop the configure (cmake/Dependencies.cmake).
  pc=$WORK/core-pkgconfig
  rm -rf "$pc" && mkdir -p "$pc"
  ln -s "$(pkg-config --variable=pcfiledir ccd)/ccd.pc" "$pc/ccd.pc"
  # A fresh cache (the objects stay): every lookup runs, and the check below sees them all.
  rm -f "$core/CMakeCache.txt"
  PKG_CONFIG_LIBDIR=$pc PKG_CONFIG_PATH='' "$CMAKE" -S "$SOURCE_DIR" -B "$core" \
    -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" "${launcher[@]}" \
    -DIKINQP_BUILD_DAEMON=OFF -DIKINQP_BUILD_SIM=OFF -DIKINQP_BUILD_TOOLS=OFF \
    -DIKINQP_BUILD_BENCH=OFF -DIKINQP_BUILD_EXAMPLES=OFF -DIKINQP_BUILD_TESTS=ON \
    -DIKINQP_TEST_INSTALL=OFF \
    -DCMAKE_DISABLE_FIND_PACKAGE_mujoco=ON -DCMAKE_DISABLE_FIND_PACKAGE_glfw3=ON \
    -DCMAKE_DISABLE_FIND_PACKAGE_lcm=ON -DCMAKE_DISABLE_FIND_PACKAGE_Java=ON \
    >"$core.configure.log" 2>&1 || { cat "$core.configure.log"; fail "core-only configure"; }
  if grep -E '^(LCM|SYSTEMD|mujoco|glfw3|Java)[A-Za-z_]*:' "$core/CMakeCache.txt"; then
    fail "the core-only configure looked for an adapter's dependency"
  fi
  # CMake lists a CMAKE_DISABLE_FIND_PACKAGE_<name> no find_package() read: none was called.
  for p in mujoco glfw3 lcm Java; do
    grep -q "^    CMAKE_DISABLE_FIND_PACKAGE_$p\$" "$core.configure.log" ||
      fail "the core-only configure called find_package($p)"
  done
  PKG_CONFIG_LIBDIR=$pc PKG_CONFIG_PATH='' "$CMAKE" --build "$core" -j2 >"$core.build.log" 2>&1 ||
    { tail -50 "$core.build.log"; fail "core-only build"; }
  for t in ikinqp-daemon ikinqp-sim ikinqp-report; do
    if find "$core" -name "$t" -type f | grep -q .; then fail "$t built in the core-only tree"; fi
  done
  # The closed-loop runs (3 minutes) are the same code as this suite's own: left to it.
  "$CTEST" --test-dir "$core" -j2 --output-on-failure -E 'ClosedLoop' || fail "core-only tests"
  n=$("$CTEST" --test-dir "$core" -N -E ClosedLoop | sed -n 's/^Total Tests: //p')
  echo "core-only: configured without LCM, MuJoCo, GLFW, systemd; $n unit tests passed"
  ;;
*) fail "unknown mode $mode" ;;
esac
