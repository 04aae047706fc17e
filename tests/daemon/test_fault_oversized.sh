#!/bin/sh
# Issue 16: a request larger than hgpd reassembles for its model and --max-horizon is
# answered from its first fragment (47f312b dropped it and the client timed out with "no
# reply"), and hgpd keeps serving.
# usage: test_fault_oversized.sh BIN_DIR FIXTURE_PROGRAM FAULT_TOOL
BIN=$1 FIXTURE=$2 TOOL=$3
. "$(dirname "$0")/test_fault_common.sh"
# A scenario of N_X states, N_U actions and a time-varying policy of HORIZON steps.
scenario() {
  awk -v nx="$1" -v nu="$2" -v h="$3" 'BEGIN {
    row = "["; for (i = 0; i < nx; ++i) row = row (i ? ", " : "") "0.01"; row = row "]"
    printf "{\"x0_mean\": %s, \"x0_cov\": [", row
    for (i = 0; i < nx; ++i) { printf "%s[", (i ? ", " : ""); for (j = 0; j < nx; ++j) printf "%s%s", (j ? ", " : ""), (i == j ? "0.001" : "0"); printf "]" }
    printf "], \"horizon\": %d, \"dt\": 0.05, \"policy\": {\"K\": [", h
    for (t = 0; t < h; ++t) { printf "%s[", (t ? ", " : ""); for (i = 0; i < nu; ++i) printf "%s%s", (i ? ", " : ""), row; printf "]" }
    printf "], \"k\": ["; for (i = 0; i < nu; ++i) printf "%s0", (i ? ", " : "")
    printf "], \"S\": ["; for (i = 0; i < nu; ++i) { printf "%s[", (i ? ", " : ""); for (j = 0; j < nu; ++j) printf "%s%s", (j ? ", " : ""), (i == j ? "0.0001" : "0"); printf "]" }
    printf "]}}\n" }'
}
start_hgpd --max-horizon 100
scenario 14 7 150 >"$T/arm.json"      # the arm's dimensions, sent to the 2-D fixture model
scenario 2 1 2100 >"$T/long.json"     # the model's dimensions, a horizon past --max-horizon
set +e
client --scenario "$T/arm.json" >/dev/null 2>"$T/e1"; rc1=$?
client --scenario "$T/long.json" >/dev/null 2>"$T/e2"; rc2=$?
set -e
[ $rc1 -eq 1 ] && grep -q "model mismatch: request of [0-9]* bytes exceeds [0-9]*.*n_x = 14" "$T/e1" ||
  fail "arm-sized request: rc $rc1, $(cat "$T/e1")"
pass "arm-sized request answered: $(cat "$T/e1")"
[ $rc2 -eq 1 ] && grep -q "bad request: request of [0-9]* bytes exceeds [0-9]*.*horizon 2100 outside 1..100" "$T/e2" ||
  fail "long request: rc $rc2, $(cat "$T/e2")"
pass "long request answered: $(cat "$T/e2")"
client --scenario "$T/scenario.json" >/dev/null 2>"$T/c" || fail "after the oversized requests: $(cat "$T/c")"
stop_hgpd
echo "test_fault_oversized: all passed"
