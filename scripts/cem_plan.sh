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
URL='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
unshare --net sh -c "
  set -e
  ip link set lo up && ip route add 224.0.0.0/4 dev lo
  '$B/hgpd' --model '$MODEL' --lcm-url '$URL' --workers 2 --deadline-ms 30000 2>'$OUT/hgpd.log' &
  pid=\$!
  for i in \$(seq 1 200); do grep -q 'serving on' '$OUT/hgpd.log' 2>/dev/null && break; sleep 0.05; done
  # The first request after hgpd joins the group is lost now and then (daemon/README.md): a
  # plain request first, retried, as a client would.
  j=0; until '$B/hgp-client' --lcm-url '$URL' --scenario '$SCENARIO' --timeout-ms 10000 >/dev/null 2>&1; do
    j=\$((j + 1)); [ \$j -lt 5 ] || { echo 'hgpd does not answer' >&2; kill \$pid; exit 1; }; done
  '$B/hgp-plan' --scenario '$SCENARIO' --lcm-url '$URL' --target $TARGET,0 $SCALE_RANGE \
    --policy-out '$OUT/policy.json' --report '$OUT/report.json' || { kill \$pid; exit 1; }
  kill \$pid; wait \$pid || true
"
# The hand-tuned controller is the scenario's own policy; one seed: the same initial states.
"$B/hgp-sim" sliding-mass --policy "$SCENARIO" --trials 2000 --seed 7 --out "$OUT/sim_hand"
"$B/hgp-sim" sliding-mass --policy "$OUT/policy.json" --trials 2000 --seed 7 --out "$OUT/sim_planned"
"$PYTHON" scripts/plot_plan.py "$OUT/report.json" "$OUT/sim_hand/policy_trials.csv" \
  "$OUT/sim_planned/policy_trials.csv" "$OUT/plan_sliding_mass.png" --state 0 --state-name "position [m]" \
  --title "sliding mass: hgp-plan (CEM on hgpd's expected cost) vs the hand-tuned PD, 2000 simulated trials" \
  --summary "$OUT/summary.json"
echo "best policy: $OUT/policy.json; plot: $OUT/plan_sliding_mass.png"
