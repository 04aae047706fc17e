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
URL='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
unshare --net sh -c "
  set -e
  ip link set lo up && ip route add 224.0.0.0/4 dev lo
  '$B/hgpd' --model '$MODEL' --lcm-url '$URL' --workers 2 --deadline-ms 60000 2>'$OUT/hgpd.log' &
  pid=\$!
  for i in \$(seq 1 600); do grep -q 'serving on' '$OUT/hgpd.log' 2>/dev/null && break; sleep 0.05; done
  # The first request after hgpd joins the group is lost now and then (daemon/README.md): a
  # plain request first, retried, as a client would.
  j=0; until '$B/hgp-client' --lcm-url '$URL' --scenario '$DATA/scenario.json' --timeout-ms 10000 >/dev/null 2>&1; do
    j=\$((j + 1)); [ \$j -lt 5 ] || { echo 'hgpd does not answer' >&2; kill \$pid; exit 1; }; done
  '$B/hgp-plan' --scenario '$DATA/scenario.json' --cost '$DATA/tip_cost.json' --lcm-url '$URL' \
    --candidates 32 --elite 6 --iterations $ITERATIONS --knots 3 --scale-sd 0.15 --offset-sd 0.02 $SCALE_RANGE \
    --mc-samples 64 --deadline-ms 60000 --policy-out '$OUT/policy.json' --report '$OUT/report.json' \
    || { kill \$pid; exit 1; }
  kill \$pid; wait \$pid || true
"
"$B/hgp-sim" arm --policy "$DATA/scenario.json" --trials "$TRIALS" --seed 7 --out "$OUT/sim_hand"
"$B/hgp-sim" arm --policy "$OUT/policy.json" --trials "$TRIALS" --seed 7 --out "$OUT/sim_planned"
"$PYTHON" scripts/plot_plan.py "$OUT/report.json" "$OUT/sim_hand/policy_trials.csv" \
  "$OUT/sim_planned/policy_trials.csv" "$OUT/plan_arm.png" --state 1 --state-name "joint 1 angle [rad]" \
  --reference "$DATA/reference.csv" \
  --title "arm: hgp-plan (CEM on hgpd's expected tip cost) vs the hand-tuned test controller, $TRIALS MuJoCo trials" \
  --summary "$OUT/summary.json"
echo "best policy: $OUT/policy.json; plot: $OUT/plan_arm.png"
