#!/usr/bin/env bash
# scripts/bench.sh - every hgp benchmark in one run (~10 minutes on 2 cores; not CI).
#   scripts/bench.sh [BUILD_DIR] [OUT_DIR]
# BUILD_DIR (default build-bench) is configured as the README's build (Release, default
# flags: the kernels pick their instruction set at run time) unless it exists; it must hold
# hgp-bench, hgpd, hgp-sim and hgp-train. OUT_DIR (default bench-out) gets the models, logs
# and one JSON per daemon run.
#
# Side by side: the commit before the speed work (HGP_BENCH_BASE, default 47f312b) is
# checked out in a git worktree (OUT_DIR/base-src) and its hgp-bench built there
# (OUT_DIR/base-build, same flags); every rollout figure is then measured for both in the
# same run, alternating base and current 3 times, and printed with the ratio of the
# medians. HGP_BENCH_BASE= (empty) skips the comparison.
# Both builds go through ccache when it is there, as scripts/build.sh's (compiler_cache.sh).
# The daemon runs need root (unshare --net): hgp-bench daemon starts hgpd inside a private
# network namespace it makes itself.
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
source "$ROOT/scripts/compiler_cache.sh"
BUILD=${1:-$ROOT/build-bench}
OUT=${2:-$ROOT/bench-out}
DURATION=${HGP_BENCH_DURATION:-8}
BASE_REF=${HGP_BENCH_BASE-47f312b}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
hgp_cache_flags "$ROOT"
[ -f "$BUILD/CMakeCache.txt" ] || cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release "${HGP_CACHE_FLAGS[@]}" >/dev/null
cmake --build "$BUILD" -j2 --target hgp-bench hgpd >/dev/null
# The simulator and trainer only when a model is missing from OUT_DIR.
if [ ! -f "$OUT/sm_d40_shared.hgp" ] || [ ! -f "$OUT/arm_d40_shared.hgp" ]; then
  cmake --build "$BUILD" -j2 --target hgp-sim hgp-train >/dev/null
fi
B=$BUILD/bin
BASE_BENCH=""
if [ -n "$BASE_REF" ]; then
  if [ ! -x "$OUT/base-build/bin/hgp-bench" ]; then
    [ -d "$OUT/base-src" ] || git -C "$ROOT" worktree add --detach "$OUT/base-src" "$BASE_REF" >/dev/null 2>&1
    # --no-warn-unused-cli: a base older than HGP_RELATIVE_FILE_NAMES does not know it.
    hgp_cache_flags "$OUT/base-src" >/dev/null
    cmake -S "$OUT/base-src" -B "$OUT/base-build" -DCMAKE_BUILD_TYPE=Release --no-warn-unused-cli "${HGP_CACHE_FLAGS[@]}" >/dev/null
    cmake --build "$OUT/base-build" -j2 --target hgp-bench >/dev/null
  fi
  BASE_BENCH=$OUT/base-build/bin/hgp-bench
fi
log() { echo "== $*"; }
{
  log "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; $(uptime)"
  log "build: $("$B/hgp-bench" rollout --rollouts 1 | head -1)"
  [ -z "$BASE_BENCH" ] || log "base ($BASE_REF): $("$BASE_BENCH" rollout --rollouts 1 | head -1)"
} | tee "$OUT/machine.txt"

# Models: sliding mass and arm D40, fitted as for the README's Tables I and II (the arm with
# scripts/arm_table.sh's --kmax 4 --inducing 32; ~30 s on 2 cores).
[ -f "$OUT/sm/D40_train.csv" ] || "$B/hgp-sim" sliding-mass --out "$OUT/sm" --seed 1 >/dev/null
[ -f "$OUT/sm_d40.hgp" ] || "$B/hgp-train" fit --data "$OUT/sm/D40_train.csv" --out "$OUT/sm_d40.hgp" --quiet
[ -f "$OUT/arm/D40_train.csv" ] || "$B/hgp-sim" arm --out "$OUT/arm" --seed 1 >/dev/null
[ -f "$OUT/arm_d40.hgp" ] || "$B/hgp-train" fit --data "$OUT/arm/D40_train.csv" --out "$OUT/arm_d40.hgp" --kmax 4 --inducing 32 --seed 1 --quiet
# The same two fits with one kernel per GP (hgp-train fit --shared-kernel, docs/SHARED_KERNEL.md).
[ -f "$OUT/sm_d40_shared.hgp" ] || "$B/hgp-train" fit --data "$OUT/sm/D40_train.csv" --out "$OUT/sm_d40_shared.hgp" --shared-kernel --quiet
[ -f "$OUT/arm_d40_shared.hgp" ] || "$B/hgp-train" fit --data "$OUT/arm/D40_train.csv" --out "$OUT/arm_d40_shared.hgp" --kmax 4 --inducing 32 --seed 1 --shared-kernel --quiet

# cpu_median BENCH ARGS...: the thread-CPU median (ms) of one hgp-bench rollout run.
cpu_median() {
  "$@" | sed -n 's/^thread CPU per rollout: median \([0-9.]*\) ms.*/\1/p'
}
# side_by_side NAME ARGS...: hgp-bench rollout ARGS for the current build (its full output
# to OUT/rollout_NAME.txt) and, alternating with it 3 times, for the base; prints both
# medians of the thread-CPU medians and their ratio.
side_by_side() {
  name=$1; shift
  "$B/hgp-bench" rollout "$@" >"$OUT/rollout_$name.txt"
  sed -n '/^rollout:/p;/^latency/p;/^thread CPU/p;/^work:/p;/^guard:/p;/^pruned:/p' "$OUT/rollout_$name.txt"
  [ -n "$BASE_BENCH" ] || return 0
  now="" before=""
  for k in 1 2 3; do
    before="$before $(cpu_median "$BASE_BENCH" rollout "$@")"
    now="$now $(cpu_median "$B/hgp-bench" rollout "$@")"
  done
  b=$(echo $before | tr ' ' '\n' | sort -n | sed -n 2p)
  c=$(echo $now | tr ' ' '\n' | sort -n | sed -n 2p)
  awk -v name="$name" -v b="$b" -v c="$c" 'BEGIN {
    printf "side by side (%s): thread-CPU median %.3f ms base, %.3f ms now: %.1fx (median of 3 alternating runs each)\n", name, b, c, b / c }'
}

log "runtime (synthetic arm-size model)"
side_by_side synthetic --rollouts 100
side_by_side synthetic_centre --rollouts 100 --centre-variance
"$B/hgp-bench" guard | tee "$OUT/guard.txt"
"$B/hgp-bench" gp | tee "$OUT/gp.txt"
log "runtime (trained models, their scenarios, 256 samples as hgpd)"
side_by_side sm --model "$OUT/sm_d40.hgp" --scenario "$OUT/sm/scenario.json" --samples 256 --rollouts 50
side_by_side arm --model "$OUT/arm_d40.hgp" --scenario "$OUT/arm/scenario.json" --samples 256 --rollouts 20
for model in sm arm; do
  side_by_side "${model}_shared" --model "$OUT/${model}_d40_shared.hgp" --scenario "$OUT/$model/scenario.json" \
    --samples 256 --rollouts 20
done
log "kernel paths (HGP_ISA): the arm D40 full request on every instruction set this CPU runs"
for isa in sse2 avx2 avx512; do
  HGP_ISA=$isa "$B/hgp-bench" rollout --model "$OUT/arm_d40.hgp" --scenario "$OUT/arm/scenario.json" --samples 256 \
    --rollouts 10 >"$OUT/rollout_arm_$isa.txt"
  ran=$(sed -n 's/.*kernels=\([a-z0-9]*\).*/\1/p' "$OUT/rollout_arm_$isa.txt" | head -1)
  [ "$ran" = "$isa" ] || { echo "HGP_ISA=$isa: this CPU does not run it (ran $ran)"; continue; }
  echo "HGP_ISA=$isa: $(sed -n 's/^thread CPU per rollout: //p' "$OUT/rollout_arm_$isa.txt")"
done
log "guard and GPs of the trained models (against svm_predict and the direct GP equations)"
for model in sm arm; do
  "$B/hgp-bench" guard --model "$OUT/${model}_d40.hgp" | tee "$OUT/guard_$model.txt"
  "$B/hgp-bench" gp --model "$OUT/${model}_d40.hgp" --repeats 1000 | tee "$OUT/gp_$model.txt"
done
log "runtime (arm D40 at hgpd's degradation rungs: 32 samples, centre-point variance, 2 and 1 components)"
for segments in 2 1; do
  side_by_side "arm_degraded_$segments" --model "$OUT/arm_d40.hgp" --scenario "$OUT/arm/scenario.json" \
    --samples 32 --centre-variance --segments $segments --rollouts 50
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
