#!/bin/sh
# The cross-entropy planner example (hgp-plan) against hgpd on the sliding mass: find the
# gain scale and offset that bring the block to rest at TARGET (beyond the sticky point at
# 1 m) with the least expected cost, compared with the scenario's hand-tuned controller, and
# both run 2000 times in the true dynamics for the simulated cost beside the predicted one.
# Without MODEL and SCENARIO it simulates the sliding mass (seed 1) and fits D40 first.
# Runs hgpd and hgp-plan in a private network namespace (loopback multicast, ttl=0).
# usage: scripts/cem_plan.sh [MODEL SCENARIO [TARGET_POSITION]]   (BUILD_DIR, OUT)
set -eu
cd "$(dirname "$0")/.."
B=$(pwd)/${BUILD_DIR:-build}/bin
OUT=$(realpath -m "${OUT:-out/cem_plan}")
mkdir -p "$OUT"
MODEL=${1:-}
SCENARIO=${2:-}
TARGET=${3:-2.5}
if [ -z "$MODEL" ]; then
  "$B/hgp-sim" sliding-mass --out "$OUT/data" --seed 1 >/dev/null
  "$B/hgp-train" fit --data "$OUT/data/D40_train.csv" --out "$OUT/sm_D40.hgp" --seed 1 --quiet >"$OUT/fit.log"
  MODEL=$OUT/sm_D40.hgp
  SCENARIO=$OUT/data/scenario.json
fi
[ -n "$SCENARIO" ] || { echo "cem_plan.sh: MODEL needs a SCENARIO" >&2; exit 2; }
URL='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
exec unshare --net sh -c "
  set -e
  ip link set lo up && ip route add 224.0.0.0/4 dev lo
  '$B/hgpd' --model '$MODEL' --lcm-url '$URL' --workers 2 --deadline-ms 30000 2>'$OUT/hgpd.log' &
  pid=\$!
  for i in \$(seq 1 200); do grep -q 'serving on' '$OUT/hgpd.log' && break; sleep 0.05; done
  '$B/hgp-plan' --scenario '$SCENARIO' --lcm-url '$URL' --target $TARGET,0 --simulate 2000 --policy-out '$OUT/policy.json'
  kill \$pid; wait \$pid || true
  echo \"best policy: $OUT/policy.json\"
"
