#!/usr/bin/env bash
# A lockstep run (sim and daemon as fast as they go, far from real time) with ikinqp-logger and
# `ikinqp-obstacles sweep`, in a private network namespace; then sweep_log_check reads the log.
#   sweep_clock_test.sh NETNS_RUN BIN_SIM BIN_DAEMON BIN_WAIT_CYCLES BIN_OBSTACLES BIN_CHECK
#                       BIN_LOGGER CONFIG URL LOG
set -eu
[ $# -eq 10 ] || { echo "sweep_clock_test.sh: expected 10 arguments" >&2; exit 2; }
netns=$1 sim=$2 daemon=$3 wait_cycles=$4 obstacles=$5 check=$6 logger=$7 config=$8 url=$9 log=${10}

# The sweep: one sphere there and back at 0.5 m/s, MOVE at 50 Hz; the checker gets the same.
id=7 radius=0.05 from="0.5 -0.3 0.8" to="0.5 0.3 0.8" speed=0.5 passes=2 rate=50

rm -f "$log"
# shellcheck disable=SC2086  # the positions split into their coordinates
"$netns" --timeout 150 \
  --log "$logger" "$url" "$log" \
  --service "$sim --config $config --lockstep --lcm-url '$url'" \
  --service "$daemon --config $config --lockstep --lcm-url '$url'" \
  -- "$wait_cycles" --lcm-url "$url" --cycles 4000 --timeout 120 \
  -- "$obstacles" --config "$config" --lcm-url "$url" \
  sweep $id $radius --from $from --to $to --speed $speed --rate $rate --passes $passes
# shellcheck disable=SC2086
"$check" "$log" "$config" $id $from $to $speed $passes $rate
