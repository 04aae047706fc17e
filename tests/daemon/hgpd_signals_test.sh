#!/bin/sh
# hgpd and hgp-client as programs: flags, a client timeout, SIGHUP with a corrupted file
# (the old model keeps serving), SIGHUP with a good one, SIGTERM and SIGINT drain and exit 0.
# Run inside a private network namespace (see CMakeLists.txt): it sends LCM multicast.
# usage: hgpd_signals_test.sh BIN_DIR FIXTURE_PROGRAM
set -eu
BIN=$1
FIXTURE=$2
# Namespace check, temp dir, cleanup, fail/pass, wait_log, client and the first fixture.
. "$(dirname "$0")/test_fault_common.sh"
crc_of() { sed -n 's/.*crc32 \([0-9a-f]*\).*/\1/p' "$1" | tail -1; }
"$FIXTURE" "$T/model2.hgp" "$T/scenario2.json" 2

# Flags: --help, unknown flags, bad values, missing required flags.
"$BIN/hgpd" --help | grep -q "usage: hgpd" || fail "hgpd --help"
"$BIN/hgp-client" --help | grep -q "usage: hgp-client" || fail "hgp-client --help"
if "$BIN/hgpd" --model "$T/model.hgp" --bogus 1 2>"$T/err"; then fail "hgpd accepted --bogus"; fi
grep -q "unknown flag --bogus" "$T/err" || fail "hgpd --bogus message"
if "$BIN/hgpd" --model "$T/model.hgp" --workers zero 2>"$T/err"; then fail "hgpd accepted --workers zero"; fi
[ "$(wc -l <"$T/err")" -eq 1 ] || fail "hgpd bad flag: not one line"
if "$BIN/hgpd" --model "$T/model.hgp" --realtime-priority 99 2>"$T/err"; then fail "hgpd accepted priority 99"; fi
grep -q "realtime-priority" "$T/err" || fail "hgpd --realtime-priority 99 message: $(cat "$T/err")"
if "$BIN/hgpd" 2>"$T/err"; then fail "hgpd ran without --model"; fi
if "$BIN/hgpd" --model "$T/missing.hgp" 2>"$T/err"; then fail "hgpd ran without a model file"; fi
if "$BIN/hgp-client" --scenario "$T/scenario.json" --mc-samples -3 2>"$T/err"; then fail "client bad flag"; fi
if "$BIN/hgp-client" 2>"$T/err"; then fail "client ran without --scenario"; fi
pass "flags"

# No daemon: the client times out with exit 3 and says so.
set +e
client --scenario "$T/scenario.json" --timeout-ms 300 >/dev/null 2>"$T/err"; rc=$?
set -e
[ $rc -eq 3 ] && grep -q "no reply within 300 ms" "$T/err" || fail "timeout: rc $rc, $(cat "$T/err")"
pass "client timeout"

hgpd_start "$T/hgpd.log" --model "$T/model.hgp" --workers 1 || fail "hgpd did not start"
client --scenario "$T/scenario.json" --out "$T/first.csv" 2>"$T/c1" || fail "first request: $(cat "$T/c1")"
[ "$(wc -l <"$T/first.csv")" -gt 20 ] || fail "CSV too short"
head -1 "$T/first.csv" | grep -q "^step,component,mode,weight,mean0,mean1,cov0_0" || fail "CSV header"
client --scenario "$T/scenario.json" --out "$T/first.json" 2>/dev/null || fail "JSON request"
grep -q '"status":"ok"' "$T/first.json" || fail "JSON status"
old_crc=$(crc_of "$T/c1")
pass "served, crc32 $old_crc"

# An error status: exit 1 with the daemon's message.
set +e
client --scenario "$T/scenario.json" --mc-samples 100000 >/dev/null 2>"$T/err"; rc=$?
set -e
[ $rc -eq 1 ] && grep -q "bad request: mc_samples 100000" "$T/err" || fail "bad request: rc $rc, $(cat "$T/err")"
pass "error status"

# SIGHUP with a truncated file: refused, logged, the old model keeps serving.
cp "$T/model.hgp" "$T/model.good"
head -c 700 "$T/model.good" >"$T/model.hgp"
kill -HUP "$HGPD_PID"
wait_log "reload refused"
client --scenario "$T/scenario.json" 2>"$T/c2" >/dev/null || fail "after a bad reload: $(cat "$T/c2")"
[ "$(crc_of "$T/c2")" = "$old_crc" ] || fail "model changed after a bad reload"
pass "SIGHUP with a corrupted file keeps crc32 $old_crc serving"

# SIGHUP with a good new model: replies name it.
cp "$T/model2.hgp" "$T/model.hgp"
kill -HUP "$HGPD_PID"
wait_log "reloaded"
client --scenario "$T/scenario.json" 2>"$T/c3" >/dev/null || fail "after a good reload"
new_crc=$(crc_of "$T/c3")
[ "$new_crc" != "$old_crc" ] || fail "model did not change after a good reload"
pass "SIGHUP with a good file serves crc32 $new_crc"

# SIGTERM drains and exits 0.
kill -TERM "$HGPD_PID"
set +e
wait "$HGPD_PID"; rc=$?
set -e
HGPD_PID=
[ $rc -eq 0 ] || fail "hgpd exit $rc after SIGTERM"
grep -q "SIGTERM: draining" "$T/hgpd.log" || fail "no drain message"
pass "SIGTERM: exit 0"

# SIGINT likewise, with a request in flight.
# start_hgpd (test_fault_common.sh) retries the first request after a fresh start, which
# is lost now and then right after the multicast group is joined (daemon/README.md).
start_hgpd
client --scenario "$T/scenario.json" >/dev/null 2>&1 || fail "second daemon"
kill -INT "$HGPD_PID"
set +e
wait "$HGPD_PID"; rc=$?
set -e
HGPD_PID=
[ $rc -eq 0 ] || fail "hgpd exit $rc after SIGINT"
pass "SIGINT: exit 0"
# --realtime-priority: the two workers at SCHED_FIFO 5, the receive thread at 6, the other
# threads at normal scheduling; it serves, and SIGTERM still drains.
start_hgpd --workers 2 --pin-workers --realtime-priority 5
grep -q "workers at SCHED_FIFO priority 5, the receive thread at 6" "$T/hgpd.log" || fail "no SCHED_FIFO log line"
# /proc/PID/task/TID/stat after "(comm) ": field 38 rt_priority, 39 policy (1 = SCHED_FIFO).
fifo=$(for f in /proc/"$HGPD_PID"/task/*/stat; do sed 's/^.*) //' "$f"; done | awk '$39 == 1 { print $38 }' | sort | tr '\n' ' ')
[ "$fifo" = "5 5 6 " ] || fail "SCHED_FIFO threads' priorities: '$fifo', expected '5 5 6 '"
client --scenario "$T/scenario.json" >/dev/null 2>"$T/c4" || fail "realtime hgpd: $(cat "$T/c4")"
stop_hgpd
pass "--realtime-priority 5: workers FIFO 5, receive thread 6, served, SIGTERM exit 0"

# Issue 16: SIGTERM during a long start-up calibration (a million guard samples, horizon
# 1000: about a minute of timed rollouts without a bound) stops it. 47f312b took the signal
# only once the calibration had finished. The calibration gives up after 10 s at the latest,
# and a cancel is seen between its timed rollouts, so 15 s is a bound, not a speed figure.
: >"$T/hgpd.log"
"$BIN/hgpd" --model "$T/model.hgp" --lcm-url "$HGP_LCM_URL" --workers 1 --mc-samples 1000000 \
  --max-horizon 1000 2>>"$T/hgpd.log" &
HGPD_PID=$!
sleep 1
kill -TERM "$HGPD_PID"
i=0
while kill -0 "$HGPD_PID" 2>/dev/null; do
  i=$((i + 1)); [ $i -gt 300 ] && fail "hgpd still running 15 s after SIGTERM during start-up"; sleep 0.05
done
set +e
wait "$HGPD_PID"; rc=$?
set -e
HGPD_PID=
[ $rc -eq 0 ] || fail "hgpd exit $rc after SIGTERM during start-up"
grep -q "SIGTERM during start-up: stopping" "$T/hgpd.log" || fail "no start-up stop message"
pass "SIGTERM during start-up calibration: exit 0"
echo "hgpd_signals_test: all passed"
