#!/bin/sh
# Issue 9: LCM 1.3.1's receive thread segfaults on an LC03 fragment 0 (of 2, message size
# 1000, fragment offset 12 + strlen(channel) + 1) followed by an 8-byte LC03 datagram.
# First shows what a plain lcm_subscribe() program does with these packets (informational:
# a fixed LCM would survive), then sends them to hgpd, which must keep serving.
# usage: test_fault_lcm_fragment.sh BIN_DIR FIXTURE_PROGRAM FAULT_TOOL
BIN=$1 FIXTURE=$2 TOOL=$3
. "$(dirname "$0")/test_fault_common.sh"

"$TOOL" subscribe "$HGP_LCM_URL" 3 >"$T/probe.out" 2>&1 &
probe=$!
i=0; while ! grep -q subscribed "$T/probe.out"; do i=$((i + 1)); [ $i -gt 100 ] && fail "probe"; sleep 0.05; done
"$TOOL" lc03-crash "$HGP_LCM_URL" >/dev/null || fail "sending the packets"
set +e
wait $probe; rc=$?
set -e
if [ $rc -gt 128 ]; then
  echo "info: a plain lcm_subscribe() program died of signal $((rc - 128)) on these packets (LCM 1.3.1 bug reproduced)"
else
  echo "info: a plain lcm_subscribe() program survived these packets (exit $rc): this LCM is not affected"
fi

start_hgpd
client --scenario "$T/scenario.json" >/dev/null 2>"$T/c0" || fail "before the packets: $(cat "$T/c0")"
for round in 1 2 3; do
  "$TOOL" lc03-crash "$HGP_LCM_URL" >/dev/null || fail "sending the packets"
done
sleep 0.1
kill -0 "$HGPD_PID" 2>/dev/null || fail "hgpd died after the LC03 packets"
client --scenario "$T/scenario.json" --out "$T/after.json" 2>"$T/c1" || fail "after the packets: $(cat "$T/c1")"
grep -q '"status":"ok"' "$T/after.json" || fail "reply after the packets is not ok"
pass "hgpd survived 3 LC03 crash pairs and answered ok"
stop_hgpd
grep -q "udp: .* [1-9][0-9]* malformed" "$T/hgpd.log" || fail "the malformed datagrams were not counted"
pass "malformed datagrams counted: $(sed -n 's/.*udp: //p' "$T/hgpd.log")"
echo "test_fault_lcm_fragment: all passed"
