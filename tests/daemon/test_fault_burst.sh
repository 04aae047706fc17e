#!/bin/sh
# Issue 9: 10,000 requests in one burst all get an answer (ok, degraded or overloaded), the
# daemon does not crash and its resident memory stays flat (VmRSS before and after).
# usage: test_fault_burst.sh BIN_DIR FIXTURE_PROGRAM FAULT_TOOL
BIN=$1 FIXTURE=$2 TOOL=$3
. "$(dirname "$0")/test_fault_common.sh"
N=${HGP_BURST_REQUESTS:-10000}
# Socket buffers that hold the whole burst: 10,000 small datagrams take ~11 MB of kernel
# accounting in hgpd's receive buffer (which also hears every reply on this URL) and as much
# in the tool's. With 8 MB each, everything rested on both receive threads draining during
# the 30 ms burst; when the host deschedules the vCPUs for 100 ms (seen in CI and in a
# clean-clone run, 2026-12-12) 2,500-4,000 datagrams were dropped by the kernel before
# hgpd could see them. hgpd and RolloutClient take the URL's size with SO_RCVBUFFORCE
# (root, as here in the test's namespace); what is tested stays the same: every request
# that reaches hgpd is answered. 64 MB asked (128 MB granted): with 32 MB an ASan run
# still lost 1,243 of 10,000 (hgpd hears its own replies on this URL too, and a small
# loopback datagram costs 2-4 KB of buffer accounting).
HGP_LCM_URL='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=67108864'
# On a failure, the namespace's UDP counters and the softnet backlog say which queue dropped.
udp_counters() { grep Udp: /proc/net/snmp | tr '\n' ' '; echo; sed 's/^/softnet: /' /proc/net/softnet_stat; }

start_hgpd
# A warm-up burst brings every buffer and LCM's own state to its working size.
"$TOOL" burst "$HGP_LCM_URL" "$T/scenario.json" 1000 20000 >"$T/warm" || fail "warm-up: $(cat "$T/warm")"
before=$(rss_kb "$HGPD_PID")
"$TOOL" burst "$HGP_LCM_URL" "$T/scenario.json" "$N" 60000 >"$T/burst" || fail "burst: $(cat "$T/burst"); $(udp_counters)"
cat "$T/burst"
kill -0 "$HGPD_PID" 2>/dev/null || fail "hgpd died in the burst"
after=$(rss_kb "$HGPD_PID")
growth=$((after - before))
echo "info: VmRSS before $before kB, after $after kB ($growth kB)"
# Flat: within 4 MB or 10 %, whichever is larger (page-granular noise, allocator caches).
limit=$((before / 10)); [ $limit -lt 4096 ] && limit=4096
[ $growth -le $limit ] || fail "VmRSS grew by $growth kB over the burst (limit $limit kB)"
pass "$N requests answered, VmRSS flat ($before -> $after kB)"
client --scenario "$T/scenario.json" >/dev/null 2>"$T/c" || fail "after the burst: $(cat "$T/c")"
stop_hgpd
pass "served after the burst, SIGTERM exit 0"
echo "test_fault_burst: all passed"
