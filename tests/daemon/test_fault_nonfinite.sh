#!/bin/sh
# Issue 9: NaN, +Inf or -Inf in any double of a request (p(x0), the policy, the bounds,
# the unscented-transform parameters) is refused BAD_REQUEST; the next clean one is served.
# usage: test_fault_nonfinite.sh BIN_DIR FIXTURE_PROGRAM FAULT_TOOL
BIN=$1 FIXTURE=$2 TOOL=$3
. "$(dirname "$0")/test_fault_common.sh"

start_hgpd
"$TOOL" nonfinite "$HGP_LCM_URL" "$T/scenario.json" >"$T/out" || fail "$(cat "$T/out")"
cat "$T/out"
kill -0 "$HGPD_PID" 2>/dev/null || fail "hgpd died"
stop_hgpd
echo "test_fault_nonfinite: all passed"
