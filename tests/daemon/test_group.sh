#!/bin/sh
# Issue 21: several hgpd on one request channel answer each request once. Three daemons
# (status period 200 ms, so a silent member is out after 600 ms) get 1,000 requests at
# 500 Hz: each answered exactly once, all three take a share. Then one is SIGKILLed
# mid-run: the requests lost are bounded by the timeout times the rate, and every request
# sent a timeout (plus a margin) after the kill is answered once. Then a fourth daemon
# joins during a run and takes a share, and leaves (SIGTERM) during the next: on one host
# each member takes or gives its share where the others hear its announcement, so nothing
# is lost or answered twice. Last, a second group on another request channel.
# usage: test_group.sh BIN_DIR FIXTURE_PROGRAM GROUP_TOOL  (inside a private network namespace)
set -eu
BIN=$1 FIXTURE=$2 TOOL=$3
. "$(dirname "$0")/../../scripts/hgpd_netns.sh"
T=$(mktemp -d)
PIDS=
cleanup() { hgpd_kill; for p in $PIDS; do kill "$p" 2>/dev/null || true; done; rm -rf "$T"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$T"/d*.log; do sed "s|^|  $(basename "$f"): |" "$f"; done; exit 1; }
pass() { echo "ok: $*"; }
in_private_netns || fail "not in a private network namespace"
"$FIXTURE" "$T/model.hgp" "$T/scenario.json" 1

# Starts daemon $1 (log $T/d$1.log; more flags after it) and waits up to 10 s for "serving on".
start_daemon() {
  n=$1; shift
  hgpd_start "$T/d$n.log" --model "$T/model.hgp" --workers 1 --status-period 0.2 "$@" || fail "daemon $n did not start"
  eval "PID$n=$HGPD_PID"; PIDS="$PIDS $HGPD_PID"
}
id_of() { sed -n 's/^hgpd: daemon id \([0-9a-f]*\)$/\1/p' "$T/d$1.log"; }
# Runs the tool; its key=value lines go to $T/$1.out.
traffic() { out=$1; shift; "$TOOL" "$HGP_LCM_URL" "$T/scenario.json" "$@" >"$T/$out.out" || fail "group tool: $out"; }
get() { sed -n "s/^$2=//p" "$T/$1.out"; }
share() { v=$(get "$1" "share.$2"); echo "${v:-0}"; }

start_daemon 1; start_daemon 2; start_daemon 3
# Every member has heard the others (each logs "3 members" once the last one joined).
i=0
until [ "$(grep -l 'members serving this model: 3' "$T"/d1.log "$T"/d2.log "$T"/d3.log | wc -l)" -eq 3 ]; do
  i=$((i + 1)); [ $i -gt 100 ] && fail "the three daemons do not see each other"; sleep 0.05
done
"$BIN/hgp-client" --status --lcm-url "$HGP_LCM_URL" --timeout-ms 2000 >"$T/status.txt" || fail "hgp-client --status"
[ "$(grep -c ' serving model ' "$T/status.txt")" -eq 3 ] || fail "hgp-client --status: $(cat "$T/status.txt")"
grep -q "group on HGP_ROLLOUT_REQUEST (status HGP_STATUS): 3 daemons" "$T/status.txt" || fail "status header"
pass "hgp-client --status lists the 3 members"

"$TOOL" junk-status "$HGP_LCM_URL" >/dev/null || fail "junk-status"
traffic stable 1000 500
[ "$(get stable answered)" -eq 1000 ] || fail "stable: $(cat "$T/stable.out")"
[ "$(get stable duplicates)" -eq 0 ] || fail "stable: duplicates: $(cat "$T/stable.out")"
[ "$(get stable daemons)" -eq 3 ] || fail "stable: not all three answered: $(cat "$T/stable.out")"
for d in 1 2 3; do
  [ "$(share stable "$(id_of $d)")" -ge 150 ] || fail "stable: daemon $d's share: $(cat "$T/stable.out")"
done
for d in 1 2 3; do
  grep -q "a status message that is not this version's was ignored" "$T/d$d.log" || fail "daemon $d: junk statuses not reported"
done
pass "malformed statuses: counted and ignored by each member"
pass "stable: 1000 requests, each answered once, shares $(share stable "$(id_of 1)") $(share stable "$(id_of 2)") $(share stable "$(id_of 3)")"

# SIGKILL daemon 1 just before request 300 (0.6 s into the run).
traffic kill 1000 500 "$PID1" 300
wait "$PID1" 2>/dev/null || true
lost=$(get kill lost); last=$(get kill last_lost_after_kill); first=$(get kill first_lost)
# Timeout 600 ms x 500 Hz = 300 requests can go to the dead member before it is out, and
# those it had received but not answered when it died (its queue and socket buffer: on a
# busy machine a few ms of requests).
[ "$lost" -le 300 ] || fail "kill: $lost lost, more than timeout x rate = 300: $(cat "$T/kill.out")"
# Nothing sent 100 ms or more before the kill is lost.
[ "$first" -ge 250 ] || fail "kill: request $first lost, sent well before the kill: $(cat "$T/kill.out")"
# From 600 ms + 200 ms of margin after the kill, every request is answered.
[ "$last" -lt 700 ] || fail "kill: request $last (sent $(( (last - 300) * 2 )) ms after the kill) lost: $(cat "$T/kill.out")"
[ "$(get kill duplicates)" -eq 0 ] || fail "kill: duplicates: $(cat "$T/kill.out")"
[ "$(share kill "$(id_of 1)")" -le 300 ] || fail "kill: the dead daemon answered after its death"
grep -q "group: daemon $(id_of 1) timed out" "$T/d2.log" || fail "daemon 2 did not log the timeout"
pass "kill: $lost of 1000 lost (bound 300; $(get kill lost_after_kill) sent after the kill), the last sent $(( (last - 300) * 2 )) ms after the kill; no duplicates"

traffic after_kill 1000 500
[ "$(get after_kill answered)" -eq 1000 ] || fail "after the kill: $(cat "$T/after_kill.out")"
[ "$(get after_kill duplicates)" -eq 0 ] || fail "after the kill: duplicates: $(cat "$T/after_kill.out")"
[ "$(get after_kill daemons)" -eq 2 ] || fail "after the kill: $(cat "$T/after_kill.out")"
pass "after the kill: 1000 requests, each answered once by the two left"

# Daemon 4 starts 0.5 s into a 2 s run.
traffic joining 1000 500 & TRAFFIC=$!
sleep 0.5
start_daemon 4
wait $TRAFFIC || fail "group tool: joining"
[ "$(get joining answered)" -eq 1000 ] || fail "joining: $(cat "$T/joining.out")"
[ "$(get joining duplicates)" -eq 0 ] || fail "joining: duplicates: $(cat "$T/joining.out")"
[ "$(share joining "$(id_of 4)")" -ge 50 ] || fail "joining: daemon 4's share: $(cat "$T/joining.out")"
pass "a fourth daemon joined mid-run: share $(share joining "$(id_of 4)") of 1000, each answered once"

traffic joined 1000 500
[ "$(get joined answered)" -eq 1000 ] || fail "joined: $(cat "$T/joined.out")"
[ "$(get joined duplicates)" -eq 0 ] || fail "joined: duplicates: $(cat "$T/joined.out")"
[ "$(share joined "$(id_of 4)")" -ge 150 ] || fail "joined: daemon 4's share: $(cat "$T/joined.out")"
pass "with four: share $(share joined "$(id_of 4)") of 1000 for the newcomer, each answered once"

# SIGTERM daemon 4 just before request 300.
traffic leaving 1000 500 "$PID4" 300 TERM
wait "$PID4" || fail "daemon 4 did not exit 0 after SIGTERM"
[ "$(get leaving answered)" -eq 1000 ] || fail "leaving: $(cat "$T/leaving.out")"
[ "$(get leaving duplicates)" -eq 0 ] || fail "leaving: duplicates: $(cat "$T/leaving.out")"
grep -q "group: daemon $(id_of 4) left" "$T/d2.log" || fail "daemon 2 did not log the leave"
pass "daemon 4 left mid-run (SIGTERM): 1000 requests, each answered once"

# A second group on its own request channel, announcing on the same status channel: the
# first group ignores it, a client of it reaches only it, --status lists both groups.
start_daemon 5 --request-channel ROBOT2_REQ
"$BIN/hgp-client" --lcm-url "$HGP_LCM_URL" --scenario "$T/scenario.json" --request-channel ROBOT2_REQ \
  --timeout-ms 3000 2>"$T/robot2.err" >/dev/null || fail "ROBOT2_REQ: $(cat "$T/robot2.err")"
grep -q "daemon $(id_of 5)\$" "$T/robot2.err" || fail "ROBOT2_REQ answered by another daemon: $(cat "$T/robot2.err")"
traffic two_groups 200 500
[ "$(get two_groups answered)" -eq 200 ] && [ "$(get two_groups duplicates)" -eq 0 ] &&
  [ "$(share two_groups "$(id_of 5)")" -eq 0 ] || fail "two groups: $(cat "$T/two_groups.out")"
"$BIN/hgp-client" --status --lcm-url "$HGP_LCM_URL" --timeout-ms 2000 >"$T/status2.txt" || fail "hgp-client --status"
grep -q "group on ROBOT2_REQ (status HGP_STATUS): 1 daemons" "$T/status2.txt" &&
  grep -q "group on HGP_ROLLOUT_REQUEST (status HGP_STATUS): 2 daemons" "$T/status2.txt" ||
  fail "status of two groups: $(cat "$T/status2.txt")"
pass "a second group on --request-channel ROBOT2_REQ: served apart, the first group undisturbed"

for p in $PID2 $PID3 $PID5; do kill -TERM "$p"; done
for p in $PID2 $PID3 $PID5; do wait "$p" || fail "a daemon did not exit 0 after SIGTERM"; done
PIDS= HGPD_PID=
echo "test_group: all passed"
