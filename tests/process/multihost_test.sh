#!/usr/bin/env bash
# Two "hosts" as two network namespaces joined by a veth pair: the sim on host A, the daemon, the
# waypoint tool and ikinqp-logger on host B, closed loop over udpm with ttl=1 (lcm.allow_remote).
#
#   multihost_test.sh SIM DAEMON WAYPOINTS WAIT_CYCLES REPORT LOGGER SCENARIO.yaml
#
# 1. One host: the same run (same scenario copy, ttl=1) in a namespace that has only lo.
# 2. Two hosts, ttl=1: passes when the daemon on B ran OK cycles on A's STATE, the sim on A
#    stepped on B's COMMAND, the veth counted at least as many packets as crossed, and the
#    outcome counts, reached waypoints, min distance and contacts match the one-host run.
# 3. Two hosts, ttl=0 (same namespaces): nothing crosses; B's daemon never leaves NO_STATE and
#    A's sim never sees a STATUS.
# Every process runs under timeout; the namespaces are deleted on exit, failure included. Needs
# root (ip netns). Multicast never touches the machine's own namespace: the veth
# is created inside A with its peer inside B.
set -u

[ $# -eq 7 ] || { echo "usage: $0 SIM DAEMON WAYPOINTS WAIT_CYCLES REPORT LOGGER SCENARIO.yaml" >&2; exit 2; }
sim=$1 daemon=$2 waypoints=$3 wait_cycles=$4 report=$5 logger=$6 scenario=$7

# In a $(...) subshell, fail also stops the test itself (USR1 to the main shell).
fail() {
  echo "multihost_test: FAIL: $*" >&2
  [ "$BASHPID" = "$$" ] || kill -USR1 $$
  exit 1
}
trap 'exit 1' USR1
note() { echo "multihost_test: $*"; }

[ "$(id -u)" -eq 0 ] || fail "needs root (ip netns add)"
for t in ip timeout awk; do
  command -v "$t" > /dev/null || fail "'$t' not found"
done

count=3             # waypoints
duration=5          # [s] per waypoint
rate=$(awk '/^rate:/ {print $2; exit}' "$scenario")
d_buff=$(awk '$1 == "d_buff:" {print $2; exit}' "$scenario")
[ -n "$rate" ] && [ -n "$d_buff" ] || fail "no rate or controller.d_buff in $scenario"
settle=1            # [s] after the last waypoint is due
cycles=$(((count * duration + settle) * rate))
url1='udpm://239.255.76.67:7667?ttl=1&recv_buf_size=4194304'
url0='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'

# Names unique per run; the pid in them lets a later run remove what a killed run left behind.
tag=ikqmh-$$-$RANDOM
nsa=$tag-a nsb=$tag-b nss=$tag-s
tmp=$(mktemp -d "${TMPDIR:-/tmp}/ikinqp-multihost.XXXXXX") || fail "mktemp"
pids=()    # services
names=()   # and their names
driver=""  # the foreground step, while it runs

# stop_pids: SIGTERM to the services, SIGKILL to those alive 3 s later. Sets service_errors to
# "NAME:STATUS" of each that ended with a status of its own (not 0, nor 143/137 from our signals).
service_errors=""
stop_pids() {
  local p i alive st
  for p in "${pids[@]}"; do kill -TERM "$p" 2> /dev/null; done
  for _ in $(seq 30); do
    alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2> /dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do kill -KILL "$p" 2> /dev/null; done
  service_errors=""
  for i in "${!pids[@]}"; do
    wait "${pids[$i]}" 2> /dev/null
    st=$?
    case $st in 0 | 143 | 137) ;; *) service_errors="$service_errors ${names[$i]}:$st" ;; esac
  done
  pids=() names=()
}
cleanup() {
  [ -n "$driver" ] && kill -TERM "$driver" 2> /dev/null
  stop_pids
  local ns p
  for ns in "$nsa" "$nsb" "$nss"; do
    # Whatever this test started that still lives in its namespaces (ip netns del alone would
    # leave it running in a namespace without a name).
    for p in $(ip netns pids "$ns" 2> /dev/null); do kill -KILL "$p" 2> /dev/null; done
    ip netns del "$ns" 2> /dev/null
  done
  if [ "${IKINQP_KEEP_TMP:-}" = 1 ]; then echo "multihost_test: outputs kept in $tmp"; else rm -rf "$tmp"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

for ns in $(ip netns list 2> /dev/null | awk '{print $1}' | grep '^ikqmh-[0-9]*-'); do
  owner=${ns#ikqmh-}
  owner=${owner%%-*}
  if ! kill -0 "$owner" 2> /dev/null; then
    for p in $(ip netns pids "$ns" 2> /dev/null); do kill -KILL "$p" 2> /dev/null; done
    ip netns del "$ns" 2> /dev/null
  fi
done

# The scenario copy: the same file with lcm.url at ttl=1 and lcm.allow_remote, beside links to
# everything next to the original so that its relative paths (gen3/...) resolve.
conf=$tmp/config
mkdir -p "$conf"
for f in "$(dirname "$scenario")"/*; do
  [ "$f" -ef "$scenario" ] || ln -s "$(cd "$(dirname "$f")" && pwd)/$(basename "$f")" "$conf/"
done
remote=$conf/remote.yaml
awk -v url="$url1" '
  /^[^ #]/ { in_lcm = ($0 ~ /^lcm:/) }
  in_lcm && /^  url:/ { print "  url: \"" url "\""; print "  allow_remote: true"; done = 1; next }
  { print }
  END { if (!done) exit 1 }' "$scenario" > "$remote" || fail "no lcm.url line in $scenario"
grep -q 'allow_remote: true' "$remote" || fail "could not write $remote"

# --- namespaces -------------------------------------------------------------------------------
nsx() { local ns=$1; shift; ip netns exec "$ns" "$@"; }
lo_up() {
  ip -n "$1" link set lo up && ip -n "$1" link set lo multicast on
}
ip netns add "$nsa" && ip netns add "$nsb" && ip netns add "$nss" || fail "ip netns add"
lo_up "$nsa" && lo_up "$nsb" && lo_up "$nss" || fail "loopback up"
ip -n "$nss" route add 224.0.0.0/4 dev lo || fail "multicast route on lo in $nss"
# The veth is made inside A, its peer inside B: it never exists in the machine's namespace.
ip -n "$nsa" link add ikq0 type veth peer name ikq1 netns "$nsb" || fail "veth pair"
for side in "$nsa ikq0 169.254.76.1/30" "$nsb ikq1 169.254.76.2/30"; do
  set -- $side
  nsx "$1" sysctl -qw "net.ipv6.conf.$2.disable_ipv6=1" 2> /dev/null  # no IPv6 chatter
  ip -n "$1" addr add "$3" dev "$2" &&
    ip -n "$1" link set "$2" multicast on up &&
    ip -n "$1" route add 224.0.0.0/4 dev "$2" || fail "address and multicast route on $2 in $1"
done
veth_up() {
  [ "$(nsx "$nsa" cat /sys/class/net/ikq0/operstate)" = up ] &&
    [ "$(nsx "$nsb" cat /sys/class/net/ikq1/operstate)" = up ]
}
for _ in $(seq 50); do veth_up && break; sleep 0.1; done
veth_up || fail "the veth pair is not up"
counter() { nsx "$1" cat "/sys/class/net/$2/statistics/$3"; }

# --- runs -------------------------------------------------------------------------------------
# start NS NAME COMMAND...: a service in namespace NS under a 240 s timeout, output to $tmp/NAME.txt
start() {
  local ns=$1 name=$2; shift 2
  # Not through nsx: $! must be the service's own pid (ip netns exec execs in place; timeout
  # passes SIGTERM on to the service). --foreground: the service gets our SIGTERM once, not again
  # through its process group.
  ip netns exec "$ns" timeout --foreground --kill-after=3 240 "$@" > "$tmp/$name.txt" 2>&1 &
  pids+=($!) names+=("$name")
}

# closed_loop LABEL SIM_NS REST_NS: sim in SIM_NS; daemon, logger and waypoints in REST_NS.
closed_loop() {
  local label=$1 ns_sim=$2 ns=$3
  # The logger first, at real-time priority. Sim and daemon keep their priority: this test runs
  # beside others, and a niced lockstep loop beside a busy test crawls (88 cycles/s seen).
  start "$ns" "$label.logger" "$(dirname "$0")/rt-logger" "$logger" "$url1" "$tmp/$label.lcmlog" \
    --allow-remote
  sleep 0.5
  start "$ns_sim" "$label.sim" "$sim" --config "$remote" --lockstep
  start "$ns" "$label.daemon" "$daemon" --config "$remote" --lockstep
  # In the background and waited for, so that a signal to this script is handled at once.
  ip netns exec "$ns" timeout --kill-after=3 110 "$wait_cycles" --lcm-url "$url1" --allow-remote \
    --cycles "$cycles" --timeout 100 \
    -- "$waypoints" --config "$remote" --append-all --count "$count" --duration "$duration" \
    > "$tmp/$label.driver.txt" 2>&1 &
  local rc
  driver=$!
  wait $driver
  rc=$?
  driver=""
  sleep 0.3  # the logger flushes every 100 ms
  stop_pids
  [ $rc = 0 ] || { tail -n 5 "$tmp/$label".*.txt >&2; fail "$label: ikinqp-wait-cycles exited $rc"; }
  [ -z "$service_errors" ] || fail "$label: services ended with an error:$service_errors"
  note "$label: $(cat "$tmp/$label.driver.txt")"
  timeout 60 "$report" "$tmp/$label.lcmlog" --config "$remote" --out "$tmp/$label.report" \
    --no-plots > "$tmp/$label.report.txt" 2>&1 || {
    cat "$tmp/$label.report.txt" >&2; fail "$label: ikinqp-report failed"; }
}

# field FILE REGEX: the number after REGEX in FILE's first matching line.
field() {
  local v
  v=$(grep -o -m 1 -E "$2 -?[0-9.]+" "$1" | awk '{print $NF}')
  [ -n "$v" ] || fail "'$2' not found in $1"
  echo "$v"
}
# count_of LABEL TYPE: the number of TYPE messages in the report's "messages:" line.
count_of() {
  local v
  v=$(grep -m 1 '^messages:' "$tmp/$1.report.txt" | grep -o -E "[0-9]+ $2," | awk '{print $1}')
  [ -n "$v" ] || fail "no $2 count in $tmp/$1.report.txt"
  echo "$v"
}
# outcomes LABEL: "OK SOFTENED HELD STALE NO_STATE ACCELERATION_RELAXED" from the report.
outcomes() {
  local f=$tmp/$1.report.txt o=""
  for k in OK SOFTENED HELD STALE NO_STATE ACCELERATION_RELAXED; do o="$o $(field "$f" "[ :]$k")"; done
  echo $o
}
# segments LABEL: per waypoint, the reference's pose error at the last cycle of its segment
# (STATUS tracking error, the report's ee_tracking.csv). The daemon has the waypoints from the
# first cycle with a nonzero error (S0): segment k ends duration*k s later. Prints "S0 REACHED",
# REACHED counting segments that ended within 1 mm and 0.01 rad; one line per segment on stderr.
segments() {
  awk -F, -v rate="$rate" -v d="$duration" -v n="$count" '
    NR == 1 { next }
    { cyc[NR] = $1; pe[NR] = $3; oe[NR] = $4; last = NR
      if (start == "" && ($3 > 1e-9 || $4 > 1e-9)) start = $1 }
    END {
      if (start == "") { print -1, 0; exit }
      r = 0
      for (k = 1; k <= n; ++k) {
        end = start + k * d * rate - 1; best = ""
        for (i = 2; i <= last; ++i) if (cyc[i] <= end) best = i
        if (best != "" && pe[best] < 1e-3 && oe[best] < 0.01) ++r
        printf "waypoint %d: segment ends at cycle %d, error %.3f mm, %.4f rad\n", k, end,
          1e3 * pe[best], oe[best] > "/dev/stderr"
      }
      print start, r
    }' "$tmp/$1.report/ee_tracking.csv"
}
# window LABEL S0: "LOGGED OK RELAXED OTHER": STATUS outcomes (the report's cycles.csv) over the
# count*duration s of the segments, from cycle S0 on.
window() {
  awk -F, -v s0="$2" -v len=$((count * duration * rate)) '
    NR > 1 && $1 >= s0 && $1 < s0 + len { ++n; if ($3 == 0) ++ok; else if ($3 == 5) ++rx; else ++other }
    END { print n + 0, ok + 0, rx + 0, other + 0 }' "$tmp/$1.report/cycles.csv"
}

declare -A relaxed_of reached_of tracking_of

# 1. One host.
closed_loop one_host "$nss" "$nss"

# 2. Two hosts, ttl=1.
b_rx0=$(counter "$nsb" ikq1 rx_packets) a_tx0=$(counter "$nsa" ikq0 tx_packets)
a_rx0=$(counter "$nsa" ikq0 rx_packets)
closed_loop two_hosts "$nsa" "$nsb"
b_rx=$(($(counter "$nsb" ikq1 rx_packets) - b_rx0)) a_tx=$(($(counter "$nsa" ikq0 tx_packets) - a_tx0))
a_rx=$(($(counter "$nsa" ikq0 rx_packets) - a_rx0))

for label in one_host two_hosts; do
  f=$tmp/$label.report.txt
  note "$label: $(grep '^messages:' "$f")"
  note "$label: $(grep '^cycles:' "$f")"
  note "$label: $(grep -E '^(min distance|sim contacts|tracking):' "$f" | tr '\n' ';')"
done
note "two_hosts: veth packets B rx $b_rx, A tx $a_tx, A rx $a_rx"

states_b=$(count_of two_hosts STATE) commands_b=$(count_of two_hosts COMMAND)
[ "$b_rx" -ge "$states_b" ] || fail "B's veth received $b_rx packets, fewer than the $states_b STATE logged on B"
statuses_b=$(count_of two_hosts STATUS)
[ "$a_rx" -ge $((commands_b + statuses_b)) ] ||
  fail "A's veth received $a_rx packets, fewer than the $commands_b COMMAND and $statuses_b STATUS logged on B"

for label in one_host two_hosts; do
  f=$tmp/$label.report.txt
  read -r ok softened held stale no_state relaxed <<< "$(outcomes $label)"
  [ "$ok" -ge $((cycles * 98 / 100)) ] || fail "$label: $ok OK cycles logged, expected about $cycles"
  [ "$softened" = 0 ] && [ "$held" = 0 ] && [ "$stale" = 0 ] ||
    fail "$label: SOFTENED $softened, HELD $held, STALE $stale (expected 0)"
  contacts=$(field "$f" "sim contacts:")
  [ "$contacts" = 0 ] || fail "$label: $contacts sim contact steps"
  min_mm=$(field "$f" "min distance:")
  awk -v m="$min_mm" -v b="$d_buff" 'BEGIN { exit !(m >= 1e3 * b - 1.0) }' ||
    fail "$label: min distance $min_mm mm below d_buff - 1 mm"
  states=$(count_of $label STATE) commands=$(count_of $label COMMAND)
  matched=$(grep -o -m 1 -E '[0-9]+ of [0-9]+ COMMAND cycles matched' "$f" | awk '{print $1}')
  # Lockstep: one COMMAND per cycle and one STATE per COMMAND (plus the sim's idle 10 Hz ones).
  # A few messages may be lost on a busy machine.
  [ "$commands" -ge $((cycles * 98 / 100)) ] && [ "$states" -ge $((commands * 98 / 100)) ] &&
    [ "$matched" -ge $((commands * 98 / 100)) ] ||
    fail "$label: $commands COMMAND, $states STATE, $matched matched (expected >= $cycles, one STATE per COMMAND)"
  read -r s0 reached_of[$label] <<< "$(segments $label 2> "$tmp/$label.segments.txt")"
  note "$label: ${reached_of[$label]} of $count waypoints reached, from cycle $s0; $(tr '\n' ';' < "$tmp/$label.segments.txt")"
  [ "$s0" -ge 1 ] || fail "$label: the daemon never had a waypoint"
  read -r logged ok relaxed other <<< "$(window $label "$s0")"
  note "$label: cycles $s0..$((s0 + count * duration * rate - 1)): $logged STATUS logged, OK $ok, ACCELERATION_RELAXED $relaxed, other $other"
  [ "$logged" -ge $((count * duration * rate * 98 / 100)) ] ||
    fail "$label: only $logged STATUS of the $((count * duration * rate)) cycles of the segments logged"
  relaxed_of[$label]=$relaxed
  tracking_of[$label]=$(field "$f" "[|]mean[|] [+] std")
done
[ "${reached_of[one_host]}" = "${reached_of[two_hosts]}" ] ||
  fail "waypoints reached: ${reached_of[two_hosts]} on two hosts, ${reached_of[one_host]} on one host"
[ "${reached_of[one_host]}" -ge 1 ] || fail "no waypoint reached on one host"
awk -v a="${relaxed_of[one_host]}" -v b="${relaxed_of[two_hosts]}" '
  BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 10 + 0.2 * a) }' ||
  fail "ACCELERATION_RELAXED cycles: ${relaxed_of[two_hosts]} on two hosts, ${relaxed_of[one_host]} on one host"
# Joint tracking (q_ref - measured q) needs COMMAND to reach the sim and STATE to come back.
awk -v a="${tracking_of[one_host]}" -v b="${tracking_of[two_hosts]}" 'BEGIN { exit !(b <= 1.25 * a + 1) }' ||
  fail "joint tracking: ${tracking_of[two_hosts]} mrad on two hosts, ${tracking_of[one_host]} mrad on one host"

# 3. Two hosts, ttl=0: the same namespaces, nothing may cross.
b_rx0=$(counter "$nsb" ikq1 rx_packets) a_rx0=$(counter "$nsa" ikq0 rx_packets)
start "$nsa" ttl0.sim "$sim" --config "$remote" --lockstep --lcm-url "$url0"
start "$nsa" ttl0.logger_a "$(dirname "$0")/rt-logger" "$logger" "$url0" "$tmp/ttl0_a.lcmlog"
start "$nsb" ttl0.daemon "$daemon" --config "$remote" --lockstep --lcm-url "$url0"
start "$nsb" ttl0.logger_b "$(dirname "$0")/rt-logger" "$logger" "$url0" "$tmp/ttl0_b.lcmlog"
sleep 4
stop_pids
[ -z "$service_errors" ] || fail "ttl0: services ended with an error:$service_errors"
b_rx=$(($(counter "$nsb" ikq1 rx_packets) - b_rx0)) a_rx=$(($(counter "$nsa" ikq0 rx_packets) - a_rx0))
timeout 60 "$report" "$tmp/ttl0_a.lcmlog" --config "$remote" --out "$tmp/ttl0_a.report" --no-plots \
  > "$tmp/ttl0_a.report.txt" 2>&1  # exits 1: A logs no STATUS
timeout 60 "$report" "$tmp/ttl0_b.lcmlog" --config "$remote" --out "$tmp/ttl0_b.report" --no-plots \
  > "$tmp/ttl0_b.report.txt" 2>&1 || { cat "$tmp/ttl0_b.report.txt" >&2; fail "ttl0: no STATUS logged on B"; }
note "ttl0: A $(grep '^messages:' "$tmp/ttl0_a.report.txt")"
note "ttl0: B $(grep '^messages:' "$tmp/ttl0_b.report.txt")"
note "ttl0: B $(grep '^cycles:' "$tmp/ttl0_b.report.txt")"
note "ttl0: veth packets B rx $b_rx, A rx $a_rx"
a_states=$(count_of ttl0_a STATE) a_statuses=$(count_of ttl0_a STATUS) b_states=$(count_of ttl0_b STATE)
read -r ok softened held stale no_state relaxed <<< "$(outcomes ttl0_b)"
[ "$a_states" -ge 10 ] || fail "ttl0: the sim on A published only $a_states STATE"
[ "$b_states" = 0 ] || fail "ttl0: $b_states STATE reached B"
[ "$a_statuses" = 0 ] || fail "ttl0: $a_statuses STATUS reached A"
[ "$no_state" -ge 10 ] && [ $((ok + softened + held + stale + relaxed)) = 0 ] ||
  fail "ttl0: the daemon on B left NO_STATE (OK $ok, NO_STATE $no_state)"
# Only the kernel's own IGMP reports may cross, never the STATE stream.
[ "$b_rx" -lt "$a_states" ] || fail "ttl0: B's veth received $b_rx packets (A sent $a_states STATE)"

note "PASS"
