#!/usr/bin/env bash
# Soak test of hgpd (issue 9; not in CI): hgpd under steady load for MINUTES (default 10)
# inside a private network namespace (ttl=0, loopback multicast only). Load: one client at
# RATE Hz (default 50) of the fixture scenario, plus every 30 s a burst of 2000 requests,
# an LC03 crash pair and a round of NaN/Inf requests. Prints client-side latency
# percentiles each minute and overall, hgpd's VmRSS at the start (after a 10 s warm-up) and
# at the end, and hgpd's final counters. Uses the programs in ${BUILD_DIR:-build}/bin
# (hgpd, hgp-client, hgpd_test_fixture, hgpd_fault_tool); builds them if missing.
# usage: scripts/soak.sh [MINUTES] [RATE_HZ]    (needs root for unshare --net)
set -euo pipefail
cd "$(dirname "$0")/.."
MINUTES=${1:-10}
RATE=${2:-50}
BUILD=${BUILD_DIR:-build}
BIN=$BUILD/bin
for p in hgpd hgp-client hgpd_test_fixture hgpd_fault_tool; do
  [ -x "$BIN/$p" ] || cmake --build "$BUILD" -j2 --target "$p"
done
BIN=$(cd "$BIN" && pwd)
. scripts/hgpd_netns.sh
run_in_private_netns env SOAK_SECONDS="${SOAK_SECONDS:-}" bash -s "$BIN" "$MINUTES" "$RATE" <<'INNER'
set -euo pipefail
BIN=$1 MINUTES=$2 RATE=$3
. scripts/hgpd_netns.sh
T=$(mktemp -d)
trap 'hgpd_kill; rm -rf "$T"' EXIT
"$BIN/hgpd_test_fixture" "$T/model.hgp" "$T/scenario.json" 1
hgpd_start "$T/hgpd.log" --model "$T/model.hgp" --workers 2
rss() { awk '/^VmRSS/ { print $2 }' /proc/$HGPD_PID/status; }
SECONDS_TOTAL=${SOAK_SECONDS:-}; [ -n "$SECONDS_TOTAL" ] || SECONDS_TOTAL=$((MINUTES * 60))
echo "soak: hgpd pid $HGPD_PID, ${MINUTES} min at ${RATE} Hz, extra faults every 30 s"
"$BIN/hgpd_fault_tool" load "$HGP_LCM_URL" "$T/scenario.json" 10 "$RATE" >/dev/null || true
rss_start=$(rss)
echo "soak: VmRSS after warm-up: $rss_start kB"
"$BIN/hgpd_fault_tool" load "$HGP_LCM_URL" "$T/scenario.json" "$SECONDS_TOTAL" "$RATE" | sed 's/^/  /' &
LOAD=$!
start=$(date +%s)
faults=0
while kill -0 $LOAD 2>/dev/null; do
  sleep 30
  kill -0 $LOAD 2>/dev/null || break
  "$BIN/hgpd_fault_tool" burst "$HGP_LCM_URL" "$T/scenario.json" 2000 20000 >"$T/burst" || echo "  burst: $(cat "$T/burst")"
  "$BIN/hgpd_fault_tool" lc03-crash "$HGP_LCM_URL" >/dev/null
  "$BIN/hgpd_fault_tool" nonfinite "$HGP_LCM_URL" "$T/scenario.json" >"$T/nf" || echo "  nonfinite: $(cat "$T/nf")"
  faults=$((faults + 1))
  kill -0 "$HGPD_PID" || { echo "soak: FAIL: hgpd died"; exit 1; }
  echo "  t=$(( $(date +%s) - start )) s: VmRSS $(rss) kB, fault rounds $faults"
done
wait $LOAD || echo "soak: the load client reported lost replies"
rss_end=$(rss)
hgpd_stop
echo "soak: VmRSS start $rss_start kB, end $rss_end kB ($((rss_end - rss_start)) kB)"
grep "stopped:" "$T/hgpd.log" | sed 's/^/soak: /'
INNER
