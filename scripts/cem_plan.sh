#!/bin/sh
# The cross-entropy planner example (hgp-plan) against hgpd on the sliding mass: find the
# gain scale and offset that bring the block to rest at TARGET (beyond the sticky point at
# 1 m) with the least expected cost, compared with the scenario's hand-tuned controller, and
# both run 2000 times in the true dynamics for the simulated cost beside the predicted one.
# Runs hgpd and hgp-plan in a private network namespace (loopback multicast, ttl=0).
# usage: scripts/cem_plan.sh [BUILD_DIR] [MODEL] [SCENARIO] [TARGET_POSITION]
set -eu
B=${1:-build}/bin
MODEL=${2:-/work/bench-out/sm_d40.hgp}
SCENARIO=${3:-/work/bench-out/sm/scenario.json}
TARGET=${4:-2.5}
URL='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
OUT=${OUT:-/tmp/hgp-cem}
mkdir -p "$OUT"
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
