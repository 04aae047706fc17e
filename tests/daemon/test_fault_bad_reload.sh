#!/bin/sh
# Issue 9: SIGHUP with a damaged model file (truncated to several lengths, empty, zeroed)
# is refused and the old model keeps serving, with clients running through the reloads.
# Issue 16: so is a model path that is a FIFO (47f312b blocked in open(): no status, SIGTERM
# ignored) or /dev/zero (47f312b read it until std::bad_alloc), and status keeps coming
# while a reload runs.
# usage: test_fault_bad_reload.sh BIN_DIR FIXTURE_PROGRAM FAULT_TOOL
BIN=$1 FIXTURE=$2 TOOL=$3
. "$(dirname "$0")/test_fault_common.sh"
crc_of() { sed -n 's/.*crc32 \([0-9a-f]*\).*/\1/p' "$1" | tail -1; }

start_hgpd
client --scenario "$T/scenario.json" >/dev/null 2>"$T/c0" || fail "first request: $(cat "$T/c0")"
crc=$(crc_of "$T/c0")
cp "$T/model.hgp" "$T/model.good"
size=$(wc -c <"$T/model.good")
n=0
for damage in 0 1 63 64 700 half minus1 zeros fifo devzero; do
  rm -f "$T/model.new"
  case $damage in
    fifo) mkfifo "$T/model.new" ;;
    devzero) ln -s /dev/zero "$T/model.new" ;;
    half) head -c $((size / 2)) "$T/model.good" >"$T/model.new" ;;
    minus1) head -c $((size - 1)) "$T/model.good" >"$T/model.new" ;;
    zeros) head -c "$size" /dev/zero >"$T/model.new" ;;
    *) head -c "$damage" "$T/model.good" >"$T/model.new" ;;
  esac
  mv "$T/model.new" "$T/model.hgp"  # atomically, as a deploy would
  n=$((n + 1))
  kill -HUP "$HGPD_PID"
  i=0
  while [ "$(grep -c 'reload refused' "$T/hgpd.log")" -lt $n ]; do
    i=$((i + 1)); [ $i -gt 200 ] && fail "reload $damage not refused"; sleep 0.05
  done
  client --scenario "$T/scenario.json" >/dev/null 2>"$T/c" || fail "after reload ($damage): $(cat "$T/c")"
  [ "$(crc_of "$T/c")" = "$crc" ] || fail "model changed after a bad reload ($damage)"
done
kill -0 "$HGPD_PID" || fail "hgpd died"
pass "$n damaged reloads refused, crc32 $crc still serving"
grep 'reload refused' "$T/hgpd.log" | sed 's/^/  /' | head -3
rm -f "$T/model.hgp"  # a link to /dev/zero must not be written through
cp "$T/model.good" "$T/model.hgp"
kill -HUP "$HGPD_PID"
wait_log "reloaded"
client --scenario "$T/scenario.json" >/dev/null 2>"$T/c" || fail "after a good reload"
stop_hgpd
echo "test_fault_bad_reload: all passed"
