#!/bin/sh
# Issue 9: hgpd killed (SIGKILL, no drain) and restarted while clients run. Clients that ask
# while it is down time out with exit 3 and "no reply within ... ms"; once it is back, the
# same client loop gets replies again.
# usage: test_fault_restart.sh BIN_DIR FIXTURE_PROGRAM FAULT_TOOL
BIN=$1 FIXTURE=$2 TOOL=$3
. "$(dirname "$0")/test_fault_common.sh"

# A client loop: one hgp-client at a time, each outcome a line "rc" in $T/loop.N.
client_loop() {
  n=0
  while [ ! -f "$T/stop" ] && [ $n -lt 400 ]; do
    n=$((n + 1))
    set +e
    "$BIN/hgp-client" --lcm-url "$HGP_LCM_URL" --scenario "$T/scenario.json" --timeout-ms 1000 \
      >/dev/null 2>"$T/err.$1.$n"
    echo $? >>"$T/loop.$1"
    set -e
  done
}
# Waits up to 15 s until loop $1 has $2 more lines equal to $3 after line $4.
wait_outcomes() {
  i=0
  while [ "$(tail -n +$(($4 + 1)) "$T/loop.$1" 2>/dev/null | grep -c "^$3\$")" -lt "$2" ]; do
    i=$((i + 1)); [ $i -gt 300 ] && fail "loop $1: fewer than $2 outcomes $3 after line $4"; sleep 0.05
  done
}
lines() { wc -l <"$T/loop.$1" 2>/dev/null || echo 0; }

start_hgpd
: >"$T/loop.1"; : >"$T/loop.2"
client_loop 1 & L1=$!
client_loop 2 & L2=$!
wait_outcomes 1 3 0 0; wait_outcomes 2 3 0 0
pass "two client loops served"

kill -KILL "$HGPD_PID"; wait "$HGPD_PID" 2>/dev/null || true; HGPD_PID=
killed_at_1=$(lines 1); killed_at_2=$(lines 2)
wait_outcomes 1 1 3 "$killed_at_1"; wait_outcomes 2 1 3 "$killed_at_2"
timeout_err=$(grep -l "no reply within 1000 ms" "$T"/err.1.* | head -1)
[ -n "$timeout_err" ] || fail "a timed-out client did not say why"
pass "while hgpd is down clients exit 3: $(cat "$timeout_err")"

start_hgpd
restarted_at_1=$(lines 1); restarted_at_2=$(lines 2)
wait_outcomes 1 3 0 "$restarted_at_1"; wait_outcomes 2 3 0 "$restarted_at_2"
touch "$T/stop"; wait $L1; wait $L2
# After the restart each loop got 3 replies (waited for above) and its last run was served;
# slow runs (an ASan build on a busy machine) may time out in between: counted, not failed.
[ "$(tail -1 "$T/loop.1")" = 0 ] && [ "$(tail -1 "$T/loop.2")" = 0 ] || fail "the last client runs failed"
bad1=$(tail -n +$((restarted_at_1 + 2)) "$T/loop.1" | grep -vc '^0$' || true)
bad2=$(tail -n +$((restarted_at_2 + 2)) "$T/loop.2" | grep -vc '^0$' || true)
echo "info: client runs unanswered after the restart: $bad1 and $bad2"
pass "after the restart both loops get replies again ($(lines 1) + $(lines 2) client runs)"
stop_hgpd
echo "test_fault_restart: all passed"
