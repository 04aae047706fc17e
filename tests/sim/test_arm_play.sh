#!/bin/sh
# hgp-sim arm --play against hgpd: simulate the arm, fit a small model (D15, 3 modes, few
# inducing points), serve it, play one trial at 10x real time with requests at three steps, and
# check that every request got an ok reply, the log has one row per predicted step and the
# predictions are sane (finite NLL, RMSE well below the state's range). Also records the session
# with lcm-logger when it is installed.
# Run inside a private network namespace (see CMakeLists.txt): it sends LCM multicast.
# usage: test_arm_play.sh BIN_DIR
set -eu
BIN=$1
. "$(dirname "$0")/../../scripts/hgpd_netns.sh"
T=$(mktemp -d)
LOGGER=
cleanup() {
  hgpd_kill
  [ -n "$LOGGER" ] && kill "$LOGGER" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; [ -f "$T/hgpd.log" ] && sed 's/^/  hgpd.log: /' "$T/hgpd.log"; exit 1; }
pass() { echo "ok: $*"; }

in_private_netns || fail "not in a private network namespace"

"$BIN/hgp-sim" arm --out "$T" --seed 3 >/dev/null || fail "hgp-sim arm"
# A reduced fit: 3 modes, 16 inducing points, few iterations (the test's time goes here).
"$BIN/hgp-train" fit --data "$T/D15_train.csv" --out "$T/arm.hgp" --kmax 3 --inducing 16 \
  --gp-iterations 20 --guard-search-points 300 --threads 2 --quiet >"$T/fit.log" || fail "fit: $(tail -1 "$T/fit.log")"
pass "fit: $(grep "^times:" "$T/fit.log")"

hgpd_start "$T/hgpd.log" --model "$T/arm.hgp" --workers 1 || fail "hgpd did not start"
if command -v lcm-logger >/dev/null 2>&1; then
  lcm-logger --lcm-url="$HGP_LCM_URL" --quiet "$T/session.lcmlog" >/dev/null 2>&1 &
  LOGGER=$!
fi

# Flags.
if "$BIN/hgp-sim" arm --play --request-at 0,200 --lcm-url "$HGP_LCM_URL" 2>"$T/err"; then fail "accepted step 200"; fi
grep -q "outside 0..99" "$T/err" || fail "request step message: $(cat "$T/err")"
if "$BIN/hgp-sim" arm --play --speed fast 2>"$T/err"; then fail "accepted --speed fast"; fi
pass "flags"

"$BIN/hgp-sim" arm --play --lcm-url "$HGP_LCM_URL" --speed 10 --request-at 0,30,60 --hgp-model "$T/arm.hgp" \
  --deadline-ms 5000 --log "$T/play.csv" --seed 2 >"$T/play.out" 2>&1 || fail "play: $(cat "$T/play.out")"
cat "$T/play.out"
[ "$(grep -c ': mode .*, ok' "$T/play.out")" -eq 3 ] || fail "not three ok replies"
grep -q "played 101 steps" "$T/play.out" || fail "not 101 steps"
# Rows: 101 + 71 + 41 predicted steps (step 0 included) and a header.
[ "$(wc -l <"$T/play.csv")" -eq 214 ] || fail "log has $(wc -l <"$T/play.csv") lines"
head -1 "$T/play.csv" | grep -q "^request_step,step,mode,weight,nll,mean0," || fail "log header"
awk '/request at step/ { for (i = 1; i <= NF; ++i) if ($i == "RMSE") { r = $(i + 1); sub(",", "", r);
       if (r + 0 > 0.2 || r == "nan" || r == "inf") bad = 1 } }
     /NLL (nan|inf|-inf)/ { bad = 1 } END { exit bad }' "$T/play.out" || fail "implausible NLL or RMSE"
pass "three requests answered and scored"

if [ -n "$LOGGER" ]; then
  sleep 0.3
  kill "$LOGGER"; wait "$LOGGER" 2>/dev/null || true; LOGGER=
  [ -s "$T/session.lcmlog" ] || fail "lcm-logger wrote nothing"
  grep -q HGP_ROBOT_STATE "$T/session.lcmlog" || fail "no HGP_ROBOT_STATE in the log"
  pass "lcm-logger recorded the session ($(wc -c <"$T/session.lcmlog") bytes)"
fi
hgpd_stop || fail "hgpd exit $?"
echo "test_arm_play: all passed"
