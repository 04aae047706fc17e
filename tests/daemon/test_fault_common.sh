#!/bin/sh
# Shared by the daemon's shell tests (hgpd_signals_test.sh, test_fault_*.sh): sourced after
# BIN and FIXTURE (and, for the fault tests, TOOL) are set.
# Each test runs in its own private network namespace (see CMakeLists.txt); every LCM URL
# has ttl=0. Everything is bounded: each wait has a timeout.
set -eu
. "$(dirname "$0")/../../scripts/hgpd_netns.sh"
T=$(mktemp -d)
cleanup() { hgpd_kill; rm -rf "$T"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; [ -f "$T/hgpd.log" ] && sed 's/^/  hgpd.log: /' "$T/hgpd.log"; exit 1; }
pass() { echo "ok: $*"; }
# Waits up to 10 s (ASan builds start slower) for a line matching $1 in the daemon's log.
wait_log() {
  i=0
  while ! grep -q "$1" "$T/hgpd.log" 2>/dev/null; do
    i=$((i + 1)); [ $i -gt 200 ] && fail "no '$1' in the log"; sleep 0.05
  done
}
client() { "$BIN/hgp-client" --lcm-url "$HGP_LCM_URL" --timeout-ms 3000 "$@"; }
# Starts hgpd with extra flags (log $T/hgpd.log) and sees it answer.
start_hgpd() {
  hgpd_start "$T/hgpd.log" --model "$T/model.hgp" --workers 1 "$@" || fail "hgpd did not start"
  hgpd_answers --scenario "$T/scenario.json" --timeout-ms 2000 || fail "hgpd does not answer after a start"
}
stop_hgpd() {
  rc=0
  hgpd_stop || rc=$?
  [ $rc -eq 0 ] || fail "hgpd exit $rc after SIGTERM"
}
rss_kb() { awk '/^VmRSS/ { print $2 }' "/proc/$1/status"; }

in_private_netns || fail "not in a private network namespace"
"$FIXTURE" "$T/model.hgp" "$T/scenario.json" 1
