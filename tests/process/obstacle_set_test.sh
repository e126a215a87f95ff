#!/usr/bin/env bash
# Issue 14: a perception-like publisher (`ikinqp-obstacles stream`) sends a set of N random
# spheres at 30 Hz of STATE time while the two arms follow waypoints, the sim and the daemon in
# lockstep, or each at its own rate (realtime: the sim --realtime, the daemon on its clock), in a
# private network namespace with lcm-logger. Then: the sim logged that it mirrors
# the N primitives; obstacle_set_check finds the SETs, the set's pairs in STATUS, no refusal and
# no contact; ikinqp-replay reruns the log with every COMMAND bit-identical (first, so that an
# incomplete log is found and the run retried once).
#   obstacle_set_test.sh lockstep|realtime NETNS_RUN BIN_DIR CONFIG URL DIR
set -u
[ $# -eq 6 ] || { echo "obstacle_set_test.sh: expected 6 arguments" >&2; exit 2; }
mode=$1 netns=$2 bin=$3 config=$4 url=$5 dir=$6
case $mode in
  lockstep) sim_mode=--lockstep daemon_mode=--lockstep ;;
  realtime) sim_mode=--realtime daemon_mode= ;;
  *) echo "obstacle_set_test.sh: mode is lockstep or realtime" >&2; exit 2 ;;
esac
mkdir -p "$dir"
log=$dir/obstacle_set_$mode.lcmlog sim_log=$dir/obstacle_set_${mode}_sim.stderr
n=300 frames=180  # 6 s of STATE time at 30 Hz

# The cloud: between and behind the arms' start, drifting 5 cm back and forth along x.
stream="$bin/tools/ikinqp-obstacles --config $config --lcm-url '$url' stream 0 --random $n
  --rate 30 --frames $frames --seed 14 --radius 0.02 --centre -0.45 0 0.55
  --half-extents 0.12 0.35 0.25 --drift 0.05 0 0 --period 3"
driver="$bin/tools/ikinqp-waypoints --config $config --lcm-url '$url' --append-all --count 3
  --duration 2 && $stream"

run() {
  rm -f "$log" "$sim_log"
  "$netns" --timeout 250 \
    --log "$bin/tools/logger/ikinqp-logger" "$url" "$log" \
    --service "exec $bin/sim/ikinqp-sim --config $config $sim_mode --lcm-url '$url' 2>$sim_log" \
    --service "$bin/daemon/ikinqp-daemon --config $config $daemon_mode --lcm-url '$url'" \
    -- "$bin/tools/report/ikinqp-wait-cycles" --lcm-url "$url" --cycles 500 --timeout 220 \
    -- bash -c "${driver//$'\n'/ }" || { echo "obstacle_set_test: the run failed"; exit 1; }
}

# A log the logger lost a packet of (a busy machine: see the README, LCM's own queue) cannot be
# replayed (exit 2): the run is retried once.
run
"$bin/tools/replay/ikinqp-replay" "$log" --config "$config" --quiet
rc=$?
if [ $rc -eq 2 ]; then
  echo "obstacle_set_test: the log is incomplete (above); one retry"
  run
  "$bin/tools/replay/ikinqp-replay" "$log" --config "$config" --quiet
  rc=$?
fi
[ $rc -eq 0 ] || { echo "obstacle_set_test: the replay differs from the log (exit $rc)"; exit 1; }
echo "obstacle_set_test: replay bit-identical"

grep "obstacle set" "$sim_log"
grep -q "obstacle set 0: $n primitives mirrored" "$sim_log" ||
  { echo "obstacle_set_test: the sim did not mirror the $n primitives"; exit 1; }
"$bin/tests/process/obstacle_set_check" "$log" "$config" 0 $n || exit 1
