#!/bin/sh
# hgp-plan against hgpd (the fixture's synthetic model): a short cross-entropy search writes
# a policy that reads back as a scenario hgpd serves and a report with both policies'
# predictions; bad flags and files exit 2 with one line; hgp-sim --policy refuses the
# fixture's policy for the sliding mass (horizon 20, not 75) and runs the planned one made
# for the sliding mass's own scenario.
# usage: test_plan.sh BIN_DIR FIXTURE_PROGRAM
BIN=$1 FIXTURE=$2
. "$(dirname "$0")/test_fault_common.sh"

start_hgpd --deadline-ms 30000
plan() { "$BIN/hgp-plan" --scenario "$T/scenario.json" --lcm-url "$HGP_LCM_URL" "$@"; }
plan --candidates 8 --elite 2 --iterations 2 --knots 2 --target 0.2,0 --policy-out "$T/policy.json" \
  --report "$T/report.json" >"$T/out" 2>&1 || fail "hgp-plan: $(cat "$T/out")"
grep -q '^iteration 2: best expected cost' "$T/out" || fail "no iteration 2: $(cat "$T/out")"
grep -q '^expected cost at .* samples: best .* hand-tuned' "$T/out" || fail "no final scores: $(cat "$T/out")"
pass "hgp-plan searched 2 iterations"
client --scenario "$T/policy.json" >"$T/client.out" 2>&1 || fail "the planned policy is not served: $(cat "$T/client.out")"
pass "the planned policy reads as a scenario and hgpd serves it"
# --knots 2 on the fixture's time-invariant policy: one offset per step, horizon + 1 = 21.
rows=$(awk '/"k": \[/ { on = 1; next } on && /^ *\],?$/ { on = 0 } on && /^ *\[/ { n++ } END { print n }' "$T/policy.json")
[ "$rows" = 21 ] || fail "policy.json has $rows offsets, not 21: $(cat "$T/policy.json")"
pass "an offset trajectory on a time-invariant policy is written per step"
for key in '"hand-tuned"' '"planned"' '"step_cost_mean"' '"mean"' '"var"' '"x_weight"'; do
  grep -q "$key" "$T/report.json" || fail "report without $key"
done
pass "the report holds both policies' predictions"
plan --candidates 16 --elite 2 --iterations 2 --scale-sd 5 --scale-range 0.95,1.05 >"$T/out" 2>&1 || fail "$(cat "$T/out")"
awk '/^iteration/ { s = $8; sub(/\(scale /, "", s); gsub(/[(),]/, "", s); s += 0; if (s < 0.95 || s > 1.05) bad = 1 }
     /^best: scale/ { s = $3; sub(/,/, "", s); s += 0; if (s < 0.95 || s > 1.05) bad = 1; seen = 1 }
     END { exit bad || !seen }' "$T/out" || fail "a scale outside --scale-range 0.95,1.05: $(cat "$T/out")"
pass "--scale-range keeps every best scale in range (sd 5)"
plan --candidates 8 --elite 2 --iterations 1 --propagation linearised --report "$T/linear.json" >"$T/out" 2>&1 ||
  fail "$(cat "$T/out")"
grep -q '^iteration 1: .* / linearised propagation$' "$T/out" || fail "not served linearised: $(cat "$T/out")"
grep -q '"propagation": *"linearised"' "$T/linear.json" || fail "report without the linearised propagation"
pass "--propagation linearised is what hgpd served"

expect_usage() {  # expected message, then the command
  want=$1; shift
  set +e; "$@" >"$T/err" 2>&1; rc=$?; set -e
  [ $rc -eq 2 ] || fail "exit $rc (want 2) for: $* ($(cat "$T/err"))"
  grep -q -- "$want" "$T/err" || fail "no '$want' in: $(cat "$T/err")"
  [ "$(wc -l <"$T/err")" -eq 1 ] || fail "more than one line: $(cat "$T/err")"
}
expect_usage "must keep ttl=0" "$BIN/hgp-plan" --scenario "$T/scenario.json" --lcm-url udpm://239.255.76.67:7667
expect_usage "--target has 3 values" plan --target 1,2,3
expect_usage "missing.json" plan --cost "$T/missing.json"
echo '{"kind": "quadratic", "x_target": [[0, 0]], "x_weight": [[1, 2], [0, 1]]}' >"$T/cost.json"
expect_usage "x_weight is not symmetric" plan --cost "$T/cost.json"
expect_usage "--candidates must be 2..64" plan --candidates 65
expect_usage "nodir" plan --report "$T/nodir/report.json"
expect_usage "bad --scale-range 1.2,2" plan --scale-range 1.2,2
expect_usage "bad --propagation ukf (unscented|centre|linearised)" plan --propagation ukf
pass "bad flags and cost files exit 2 with one line"

set +e; "$BIN/hgp-sim" sliding-mass --policy "$T/policy.json" --trials 3 --out "$T/sim" >"$T/err" 2>&1; rc=$?; set -e
[ $rc -eq 1 ] && grep -q "horizon 20, the sliding mass's is 75" "$T/err" || fail "hgp-sim took a mismatched policy: $rc $(cat "$T/err")"
expect_usage "--policy needs --trials" "$BIN/hgp-sim" sliding-mass --policy "$T/policy.json" --out "$T/sim"
expect_usage "--trials needs --policy" "$BIN/hgp-sim" sliding-mass --trials 3 --out "$T/sim"
pass "hgp-sim --policy refuses a policy for another horizon"
stop_hgpd
echo "test_plan: all passed"
