#!/bin/sh
# The cross-entropy planner example (hgp-plan) against hgpd on the sliding mass: find the
# gain scale and offset that bring the block to rest at TARGET (beyond the sticky point at
# 1 m) with the least expected cost, compared with the scenario's hand-tuned controller; then
# both run 2000 times in the simulator (hgp-sim sliding-mass --policy) and the predicted
# against the simulated outcome plotted (scripts/plot_plan.py) into OUT/plan_sliding_mass.png.
# The gain scale stays in [0.5, 1.5] (SCALE_RANGE= searches without it: the search then finds
# the model's errors, BENCHMARKS.md 9.1; the D40 data hold the hand-tuned gains only).
# Without MODEL and SCENARIO it simulates the sliding mass (seed 1) and fits D40 first.
# Runs hgpd and hgp-plan in a private network namespace (loopback multicast, ttl=0).
# usage: scripts/cem_plan.sh [MODEL SCENARIO [TARGET_POSITION]]   (BUILD_DIR, OUT, PYTHON, SCALE_RANGE)
set -eu
cd "$(dirname "$0")/.."
B=$(pwd)/${BUILD_DIR:-build}/bin
. scripts/hgpd_netns.sh
OUT=$(realpath -m "${OUT:-out/cem_plan}")
PYTHON=${PYTHON:-/usr/bin/python3}
mkdir -p "$OUT"
MODEL=${1:-}
SCENARIO=${2:-}
TARGET=${3:-2.5}
SCALE_RANGE=${SCALE_RANGE---scale-range 0.5,1.5}
if [ -z "$MODEL" ]; then
  "$B/hgp-sim" sliding-mass --out "$OUT/data" --seed 1 >/dev/null
  "$B/hgp-train" fit --data "$OUT/data/D40_train.csv" --out "$OUT/sm_D40.hgp" --seed 1 --quiet >"$OUT/fit.log"
  MODEL=$OUT/sm_D40.hgp
  SCENARIO=$OUT/data/scenario.json
fi
[ -n "$SCENARIO" ] || { echo "cem_plan.sh: MODEL needs a SCENARIO" >&2; exit 2; }
# $SCALE_RANGE unquoted: empty or a flag and its value.
run_in_private_netns sh -c '
  set -e
  . scripts/hgpd_netns.sh
  BIN=$1 OUT=$2 MODEL=$3 SCENARIO=$4 TARGET=$5
  shift 5
  trap hgpd_kill EXIT
  hgpd_start "$OUT/hgpd.log" --model "$MODEL" --workers 2 --deadline-ms 30000
  hgpd_answers --scenario "$SCENARIO" --timeout-ms 10000 || { echo "hgpd does not answer" >&2; exit 1; }
  "$BIN/hgp-plan" --scenario "$SCENARIO" --lcm-url "$HGP_LCM_URL" --target "$TARGET,0" "$@" \
    --policy-out "$OUT/policy.json" --report "$OUT/report.json" || exit 1
  hgpd_stop || true
' sh "$B" "$OUT" "$MODEL" "$SCENARIO" "$TARGET" $SCALE_RANGE
# The hand-tuned controller is the scenario's own policy; one seed: the same initial states.
"$B/hgp-sim" sliding-mass --policy "$SCENARIO" --trials 2000 --seed 7 --out "$OUT/sim_hand"
"$B/hgp-sim" sliding-mass --policy "$OUT/policy.json" --trials 2000 --seed 7 --out "$OUT/sim_planned"
"$PYTHON" scripts/plot_plan.py "$OUT/report.json" "$OUT/sim_hand/policy_trials.csv" \
  "$OUT/sim_planned/policy_trials.csv" "$OUT/plan_sliding_mass.png" --state 0 --state-name "position [m]" \
  --title "sliding mass: hgp-plan (CEM on hgpd's expected cost) vs the hand-tuned PD, 2000 simulated trials" \
  --summary "$OUT/summary.json"
echo "best policy: $OUT/policy.json; plot: $OUT/plan_sliding_mass.png"
