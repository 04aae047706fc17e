#!/bin/sh
# The cross-entropy planner example (hgp-plan) on the MuJoCo arm: the gain scale and an offset
# trajectory (3 knots per joint, piecewise linear) of the test controller that minimise the
# expected peg-tip error along the reference, stated over the joint state by hgp-sim arm's
# tip_cost.json (sim/src/arm_tip_cost.hpp). hgpd scores each population of 32 at 64 samples
# per component (a cheaper rung than its default); the hand-tuned and the planned policy are
# scored again at hgpd's default, then each runs TRIALS times in MuJoCo (hgp-sim arm
# --policy) and the predicted against the simulated outcome is plotted into
# OUT/plan_arm.png. Not in demo.sh: the arm fit alone takes minutes on 2 cores.
# Without MODEL and DATA_DIR it simulates the arm (seed 1) and fits D40 as scripts/bench.sh
# does (--kmax 4 --inducing 32). Runs hgpd and hgp-plan in a private network namespace
# (loopback multicast, ttl=0).
# usage: scripts/cem_plan_arm.sh [MODEL DATA_DIR]   (BUILD_DIR, OUT, PYTHON, TRIALS, ITERATIONS, SCALE_RANGE)
set -eu
cd "$(dirname "$0")/.."
B=$(pwd)/${BUILD_DIR:-build}/bin
. scripts/hgpd_netns.sh
OUT=$(realpath -m "${OUT:-out/cem_plan_arm}")
PYTHON=${PYTHON:-/usr/bin/python3}
TRIALS=${TRIALS:-200}
ITERATIONS=${ITERATIONS:-5}
# The D40 data hold P-gain scales 0.95-1.10 and the test set 0.90: the search stays there
# (SCALE_RANGE= searches without it: it then finds the model's errors, BENCHMARKS.md 9.1).
SCALE_RANGE=${SCALE_RANGE---scale-range 0.9,1.1}
mkdir -p "$OUT"
MODEL=${1:-}
DATA=${2:-}
if [ -z "$MODEL" ]; then
  DATA=$OUT/data
  [ -f "$DATA/D40_train.csv" ] || "$B/hgp-sim" arm --out "$DATA" --seed 1 >/dev/null
  MODEL=$OUT/arm_d40.hgp
  [ -f "$MODEL" ] || "$B/hgp-train" fit --data "$DATA/D40_train.csv" --out "$MODEL" --kmax 4 --inducing 32 \
    --seed 1 --quiet >"$OUT/fit.log"
fi
[ -n "$DATA" ] || { echo "cem_plan_arm.sh: MODEL needs a DATA_DIR (hgp-sim arm --out)" >&2; exit 2; }
DATA=$(realpath "$DATA")
# $SCALE_RANGE unquoted: empty or a flag and its value. 30 s for hgpd to start: its start-up
# calibration alone may take 10 s on the arm model.
run_in_private_netns env HGPD_START_SECONDS=30 sh -c '
  set -e
  . scripts/hgpd_netns.sh
  BIN=$1 OUT=$2 MODEL=$3 DATA=$4 ITERATIONS=$5
  shift 5
  trap hgpd_kill EXIT
  hgpd_start "$OUT/hgpd.log" --model "$MODEL" --workers 2 --deadline-ms 60000
  hgpd_answers --scenario "$DATA/scenario.json" --timeout-ms 10000 || { echo "hgpd does not answer" >&2; exit 1; }
  "$BIN/hgp-plan" --scenario "$DATA/scenario.json" --cost "$DATA/tip_cost.json" --lcm-url "$HGP_LCM_URL" \
    --candidates 32 --elite 6 --iterations "$ITERATIONS" --knots 3 --scale-sd 0.15 --offset-sd 0.02 "$@" \
    --mc-samples 64 --deadline-ms 60000 --policy-out "$OUT/policy.json" --report "$OUT/report.json" || exit 1
  hgpd_stop || true
' sh "$B" "$OUT" "$MODEL" "$DATA" "$ITERATIONS" $SCALE_RANGE
"$B/hgp-sim" arm --policy "$DATA/scenario.json" --trials "$TRIALS" --seed 7 --out "$OUT/sim_hand"
"$B/hgp-sim" arm --policy "$OUT/policy.json" --trials "$TRIALS" --seed 7 --out "$OUT/sim_planned"
"$PYTHON" scripts/plot_plan.py "$OUT/report.json" "$OUT/sim_hand/policy_trials.csv" \
  "$OUT/sim_planned/policy_trials.csv" "$OUT/plan_arm.png" --state 1 --state-name "joint 1 angle [rad]" \
  --reference "$DATA/reference.csv" \
  --title "arm: hgp-plan (CEM on hgpd's expected tip cost) vs the hand-tuned test controller, $TRIALS MuJoCo trials" \
  --summary "$OUT/summary.json"
echo "best policy: $OUT/policy.json; plot: $OUT/plan_arm.png"
