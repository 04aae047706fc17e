#!/bin/sh
# scripts/bench.sh - every hgp benchmark in one run (<= 10 minutes on 2 cores; not CI).
#   scripts/bench.sh [BUILD_DIR] [OUT_DIR]
# BUILD_DIR (default build-bench, configured Release with -DHGP_NATIVE=ON unless it exists)
# must hold hgp-bench, hgpd, hgp-sim and hgp-train; OUT_DIR (default bench-out) gets the
# models, logs and one JSON per daemon run. The daemon runs need root (unshare --net):
# hgp-bench daemon starts hgpd inside a private network namespace it makes itself.
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${1:-$ROOT/build-bench}
OUT=${2:-$ROOT/bench-out}
DURATION=${HGP_BENCH_DURATION:-8}
mkdir -p "$OUT"
[ -f "$BUILD/CMakeCache.txt" ] || cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DHGP_NATIVE=ON >/dev/null
cmake --build "$BUILD" -j2 --target hgp-bench hgpd >/dev/null
# The simulator and trainer only when a model is missing from OUT_DIR.
if [ ! -f "$OUT/sm_d40.hgp" ] || [ ! -f "$OUT/arm_d40.hgp" ]; then
  cmake --build "$BUILD" -j2 --target hgp-sim hgp-train >/dev/null
fi
B=$BUILD/bin
log() { echo "== $*"; }
{
  log "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; $(uptime)"
  log "build: $("$B/hgp-bench" rollout --rollouts 1 | head -1)"
} | tee "$OUT/machine.txt"

# Models: sliding mass and arm D40, fitted as for the README's Tables I and II (the arm with
# scripts/arm_table.sh's --kmax 4 --inducing 32; ~30 s on 2 cores).
[ -f "$OUT/sm/D40_train.csv" ] || "$B/hgp-sim" sliding-mass --out "$OUT/sm" --seed 1 >/dev/null
[ -f "$OUT/sm_d40.hgp" ] || "$B/hgp-train" fit --data "$OUT/sm/D40_train.csv" --out "$OUT/sm_d40.hgp" --quiet
[ -f "$OUT/arm/D40_train.csv" ] || "$B/hgp-sim" arm --out "$OUT/arm" --seed 1 >/dev/null
[ -f "$OUT/arm_d40.hgp" ] || "$B/hgp-train" fit --data "$OUT/arm/D40_train.csv" --out "$OUT/arm_d40.hgp" --kmax 4 --inducing 32 --seed 1 --quiet

log "runtime (synthetic arm-size model)"
"$B/hgp-bench" rollout --rollouts 200 | tee "$OUT/rollout.txt"
"$B/hgp-bench" rollout --rollouts 100 --centre-variance | tee "$OUT/rollout_centre.txt"
"$B/hgp-bench" guard | tee "$OUT/guard.txt"
"$B/hgp-bench" gp | tee "$OUT/gp.txt"
log "runtime (trained models, their scenarios, 256 samples as hgpd)"
"$B/hgp-bench" rollout --model "$OUT/sm_d40.hgp" --scenario "$OUT/sm/scenario.json" --samples 256 --rollouts 50 | tee "$OUT/rollout_sm.txt"
"$B/hgp-bench" rollout --model "$OUT/arm_d40.hgp" --scenario "$OUT/arm/scenario.json" --samples 256 --rollouts 20 | tee "$OUT/rollout_arm.txt"
log "guard and GPs of the trained models (against svm_predict and the direct GP equations)"
for model in sm arm; do
  "$B/hgp-bench" guard --model "$OUT/${model}_d40.hgp" | tee "$OUT/guard_$model.txt"
  "$B/hgp-bench" gp --model "$OUT/${model}_d40.hgp" --repeats 1000 | tee "$OUT/gp_$model.txt"
done
log "runtime (arm D40 at hgpd's degradation rungs: 32 samples, centre-point variance, 2 and 1 components)"
for segments in 2 1; do
  "$B/hgp-bench" rollout --model "$OUT/arm_d40.hgp" --scenario "$OUT/arm/scenario.json" --samples 32 \
    --centre-variance --segments $segments --rollouts 50 | tee "$OUT/rollout_arm_degraded_$segments.txt"
done

# Daemon: N clients x R Hz, 20 ms deadline, 2 workers, pinned.
for model in sm arm; do
  case $model in
    sm) rates="20 50"; clients="1 4 8" ;;
    arm) rates="10 20 50"; clients="1 2 4 8" ;;
  esac
  for r in $rates; do
    for n in $clients; do
      log "daemon $model: $n clients x $r Hz"
      scenario=$OUT/$model/scenario.json
      "$B/hgp-bench" daemon --model "$OUT/${model}_d40.hgp" --scenario "$scenario" \
        --clients "$n" --rate "$r" --duration "$DURATION" --deadline-ms 20 --workers 2 --pin \
        --json "$OUT/daemon_${model}_${n}x${r}.json" | tee -a "$OUT/daemon.txt"
    done
  done
done
# The target point (arm D40, 4 clients x 20 Hz) four more times: on a shared machine one run
# says little about a count of rare misses.
for k in 2 3 4 5; do
  log "daemon arm: 4 clients x 20 Hz, run $k"
  "$B/hgp-bench" daemon --model "$OUT/arm_d40.hgp" --scenario "$OUT/arm/scenario.json" \
    --clients 4 --rate 20 --duration "$DURATION" --deadline-ms 20 --workers 2 --pin \
    --json "$OUT/daemon_arm_4x20_run$k.json" | tee -a "$OUT/daemon.txt"
done
log "done: $(uptime)"
