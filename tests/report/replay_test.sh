#!/usr/bin/env bash
# A logged closed-loop run in a private network namespace, replayed offline by ikinqp-replay:
# every COMMAND bit-identical; a what-if (--set controller.damping=1.0e-2) differs and --compare
# names the first differing cycle; ikinqp-report finds no gap in the log; a log without one
# cycle's STATUS and a cut file stop the replay with a message naming the cycle.
#   replay_test.sh lockstep|realtime NETNS BIN_DIR CONFIG URL DIR
# lockstep: the two-arm scenario with waypoints and runtime obstacles (add, move with a velocity,
# attach, remove). realtime: the daemon at its rate, the sim --realtime, waypoints sent while it
# runs (over 10 s). realtime_capped: the same with qp_max_time 10 us, so that solves run out of
# time on any machine: the replay stops them at the same steps (it must say it did).
# realtime_stalled: the same with the daemon (on one core) stopped for 0.3 s mid-run: its STATE
# goes stale, and the burst that follows overflows its STATE ring; the replay must say it counted
# those refusals from STATUS. A log the logger lost a packet of is detected by the replay:
# retried once.
set -u
[ $# -eq 6 ] || { echo "replay_test.sh: expected 6 arguments" >&2; exit 2; }
mode=$1 netns=$2 bin=$3 config=$4 url=$5 dir=$6
mkdir -p "$dir"
log=$dir/$mode.lcmlog
if [ "$mode" = realtime_capped ]; then
  capped=$dir/capped.yaml
  ln -sfn "$(cd "$(dirname "$config")" && pwd)/gen3" "$dir/gen3"  # its relative paths
  sed 's/^controller:$/controller:\n  qp_max_time: 1.0e-5/' "$config" > "$capped"
  grep -q "qp_max_time: 1.0e-5" "$capped" || { echo "replay_test: no controller: in $config"; exit 2; }
  config=$capped
fi
run_lockstep() {
  local obs="$bin/tools/ikinqp-obstacles --config $config --lcm-url '$url'"
  local driver="$bin/tools/ikinqp-waypoints --config $config --lcm-url '$url' --append-all --count 3 --duration 1.5 &&
    $obs add 3 sphere 0.05 --at 0.6 0.0 1.4 --velocity 0 0.05 0 && sleep 0.3 &&
    $obs move 3 --at 0.6 0.1 1.3 --velocity 0 -0.05 0 && sleep 0.3 &&
    $obs add 4 sphere 0.02 --at 0.0 -0.2 1.25 && $obs attach 4 left Bracelet_Link && sleep 0.3 &&
    $obs remove 3 && sleep 0.3 && $obs remove 4"
  "$netns" --timeout 200 \
    --log "$bin/tools/logger/ikinqp-logger" "$url" "$log" \
    --service "$bin/sim/ikinqp-sim --config $config --lockstep --lcm-url '$url'" \
    --service "$bin/daemon/ikinqp-daemon --config $config --lockstep --lcm-url '$url'" \
    -- "$bin/tools/report/ikinqp-wait-cycles" --lcm-url "$url" --cycles 3000 --timeout 180 \
    -- bash -c "$driver"
}

run_realtime_capped() { run_realtime; }

daemon_pid() {  # the pid whose command line is exactly "$*"
  local p
  for p in $(pgrep -x ikinqp-daemon); do
    [ "$(tr '\0' ' ' < "/proc/$p/cmdline" 2> /dev/null)" = "$* " ] && echo "$p"
  done
}

run_realtime_stalled() {
  (sleep 5 && pid=$(daemon_pid "$bin/daemon/ikinqp-daemon" --config "$config" --lcm-url "$url") &&
    [ -n "$pid" ] && kill -STOP "$pid" && sleep 0.3 && kill -CONT "$pid") &
  local stall=$!
  run_realtime "taskset -c 0"
  local rc=$?
  wait $stall || { echo "replay_test: the daemon was not stopped and continued"; return 2; }
  return $rc
}

run_realtime() {  # [PREFIX of the daemon's command]
  "$netns" --timeout 200 \
    --log "$bin/tools/logger/ikinqp-logger" "$url" "$log" \
    --service "$bin/sim/ikinqp-sim --config $config --realtime --lcm-url '$url'" \
    --service "${1:-} $bin/daemon/ikinqp-daemon --config $config --lcm-url '$url'" \
    -- "$bin/tools/report/ikinqp-wait-cycles" --lcm-url "$url" --cycles 3000 --timeout 180 \
    -- "$bin/tools/ikinqp-waypoints" --config "$config" --lcm-url "$url" --count 4 --duration 2.5
}

attempt() {
  rm -f "$log"
  "run_$mode" > "$dir/$mode.run.txt" 2>&1 || { cat "$dir/$mode.run.txt"; return 2; }
  "$bin/tools/replay/ikinqp-replay" "$log" --config "$config" --out "$dir/$mode.replay.lcmlog" \
    2>&1 | tee "$dir/$mode.replay.txt"
  return "${PIPESTATUS[0]}"
}

attempt
rc=$?
if [ $rc -eq 2 ]; then
  echo "replay_test: the replay could not follow the log (above); one retry"
  attempt
  rc=$?
fi
[ $rc -eq 0 ] || { echo "replay_test: the replay differs from the log (exit $rc)"; exit 1; }
if [ "$mode" = realtime_capped ] && ! grep -q "time cap stopped" "$dir/$mode.replay.txt"; then
  echo "replay_test: no solve of the live run met its 10 us cap: the test proves nothing"
  exit 1
fi
if [ "$mode" = realtime_stalled ] && ! grep -q "refused for a full ring" "$dir/$mode.replay.txt"; then
  echo "replay_test: the stall overflowed no ring: the test proves nothing"
  exit 1
fi

# A log without one cycle's STATUS, and a cut file: the replay stops and names the cycle.
"$bin/tests/report/report_log_cut" "$log" "$dir/$mode.cut.lcmlog" IKINQP_STATUS 1000 > /dev/null ||
  { echo "replay_test: log_cut failed"; exit 1; }
why=$("$bin/tools/replay/ikinqp-replay" "$dir/$mode.cut.lcmlog" --config "$config" 2>&1)
rc=$?
echo "cycle missing: exit $rc: $why"
[ $rc -eq 2 ] && echo "$why" | grep -q "cycle [0-9]*: the log lacks the STATUS of update 1000" ||
  { echo "replay_test: a missing cycle was not named"; exit 1; }
size=$(stat -c %s "$log")
head -c $((size * 2 / 3)) "$log" > "$dir/$mode.cut.lcmlog"
why=$("$bin/tools/replay/ikinqp-replay" "$dir/$mode.cut.lcmlog" --config "$config" 2>&1)
rc=$?
echo "truncated: exit $rc: $(echo "$why" | grep truncated)"
[ $rc -eq 2 ] && echo "$why" | grep -q "truncated after cycle [0-9]" ||
  { echo "replay_test: a truncated log was not named"; exit 1; }

report=$("$bin/tools/report/ikinqp-report" "$log" --no-plots --out "$dir/$mode.report")
echo "$report" | head -3
echo "$report" | head -3 | grep -q "log complete" || { echo "replay_test: gaps in the log"; exit 1; }

# The weight of |v|^2 enters every cycle's QP, so the what-if differs once an arm moves
# (xi only near a pair: arms a starved run kept apart never used it).
"$bin/tools/replay/ikinqp-replay" "$log" --config "$config" --set controller.damping=1.0e-2 \
  --out "$dir/$mode.whatif.lcmlog" --quiet || { echo "replay_test: --set replay failed"; exit 1; }
cmp=$("$bin/tools/report/ikinqp-report" --compare "$log" "$dir/$mode.whatif.lcmlog" --no-plots \
  --out "$dir/$mode.compare")
echo "$cmp"
echo "$cmp" | grep -q "first differing cycle: [0-9]" ||
  { echo "replay_test: damping = 1e-2 did not differ"; exit 1; }
exit 0
