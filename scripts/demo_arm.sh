#!/usr/bin/env bash
# The arm experiment end to end (a few minutes): simulate, fit D15 with the arm's options, evaluate,
# draw Fig. 6a/6c, then play one test trial in real time against hgpd over LCM inside a private
# network namespace (LCM is UDP multicast; ttl=0 and the namespace keep it here).
#   scripts/demo_arm.sh [OUT_DIR]        (default build/demo/arm; programs from ${BUILD_DIR:-build}/bin)
# The full-size D15 fit is used (about 10-20 s of CPU); the table over seeds is scripts/arm_table.sh.
# Needs root (unshare --net) for the --play part.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=$(realpath "${BUILD_DIR:-build}/bin")
OUT=$(realpath -m "${1:-build/demo/arm}")
for f in hgp-sim hgp-train hgpd; do
  [ -x "$BIN/$f" ] || { echo "demo_arm: missing $BIN/$f (build first)" >&2; exit 2; }
done
. scripts/hgpd_netns.sh

if [ "${HGP_IN_NETNS:-}" != 1 ]; then
  mkdir -p "$OUT"
  echo "== arm: simulate (seed 1)"
  # Full output to a log, its head on screen (a pipe into head would end hgp-sim by SIGPIPE).
  "$BIN/hgp-sim" arm --out "$OUT" --seed 1 >"$OUT/hgp-sim.log"
  head -n 5 "$OUT/hgp-sim.log"
  echo "== arm: fit D15 (--kmax 4 --inducing 32: free motion, platform, edge, sliding along the edge)"
  "$BIN/hgp-train" fit --data "$OUT/D15_train.csv" --out "$OUT/D15.hgp" --kmax 4 --inducing 32 --quiet | tail -n 3
  echo "== arm: eval D15 (long-term prediction of the 5 test trials from p(x0))"
  "$BIN/hgp-train" eval --model "$OUT/D15.hgp" --test "$OUT/D15_test.csv" --scenario "$OUT/scenario.json" \
    --json "$OUT/D15_eval.json"
  echo "== arm: plots (Fig. 6a tip position through FK by the UT, Fig. 6c joint velocity)"
  "$BIN/hgp-sim" arm-plot --rollout "$OUT/D15_eval.json" --test "$OUT/D15_test.csv" --out "$OUT/arm_fig6.png"
  echo "== arm: --play against hgpd in a private network namespace"
  run_in_private_netns env BUILD_DIR="$BIN/.." "$0" "$OUT"
  exit
fi

LOGGER=
trap 'hgpd_kill; [ -n "$LOGGER" ] && kill "$LOGGER" 2>/dev/null || true' EXIT
hgpd_start "$OUT/hgpd.log" --model "$OUT/D15.hgp" --workers 1
if command -v lcm-logger >/dev/null 2>&1; then
  lcm-logger --lcm-url="$HGP_LCM_URL" --quiet --force "$OUT/play.lcmlog" >/dev/null 2>&1 &
  LOGGER=$!
fi
# Real time (dt = 0.05 s per step, 5 s for the trial); requests before, between and after the contacts.
"$BIN/hgp-sim" arm --play --lcm-url "$HGP_LCM_URL" --request-at 0,20,40,60 --hgp-model "$OUT/D15.hgp" \
  --deadline-ms 5000 --log "$OUT/play.csv"
if [ -n "$LOGGER" ]; then
  sleep 0.3; kill "$LOGGER"; wait "$LOGGER" 2>/dev/null || true; LOGGER=
  echo "recorded the session to $OUT/play.lcmlog (replay: lcm-logplayer --lcm-url='$HGP_LCM_URL' $OUT/play.lcmlog)"
fi
hgpd_stop || { echo "demo_arm: hgpd did not exit cleanly" >&2; exit 1; }
trap - EXIT
echo "demo_arm: results in $OUT (D15_eval.json, arm_fig6.png, play.csv, hgpd.log)"
