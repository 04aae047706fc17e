#!/usr/bin/env bash
# The main job end to end on a fresh Debian 12 machine: install what is missing, build,
# then the paper's sliding-mass experiment (simulate, fit, evaluate against the GP baseline,
# plot, print Table I's rows) and a rollout served by hgpd over LCM in a private network
# namespace, the cross-entropy planner example on batch requests, then the 7-DOF arm experiment (D15 fit, Fig. 6, a real-time --play against
# hgpd). Outputs go to ${OUT:-out/demo}.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
scripts/build.sh
BIN="$(pwd)/${BUILD_DIR:-build}/bin"
OUT="$(realpath -m "${OUT:-out/demo}")"
SEED=1  # Table I rows below are for data seed 1
mkdir -p "$OUT"
SECONDS=0

echo "== sliding mass, seed $SEED: simulate, fit, eval (ours) and baseline gp, for D15 and D40"
HGP_BIN="$BIN" WORK_DIR="$OUT/sliding_mass" GP_OPTS="--inducing 64" scripts/sliding_mass_table.sh 1

DATA="$OUT/sliding_mass/seed1"
for set in D15 D40; do
  "$BIN/hgp-train" eval --model "$DATA/$set.hgp" --test "$DATA/${set}_test.csv" \
    --scenario "$DATA/scenario.json" --seed "$SEED" --plot "$OUT/sliding_mass_${set}.png" >/dev/null
  echo "plot: $OUT/sliding_mass_${set}.png"
done
echo "== model"
"$BIN/hgp-train" inspect "$DATA/D15.hgp" >"$OUT/inspect_D15.txt"
head -n 16 "$OUT/inspect_D15.txt"

echo "== hgpd: one rollout over LCM (private network namespace)"
BUILD_DIR="${BUILD_DIR:-build}" scripts/demo_daemon.sh "$DATA/D15.hgp" "$DATA/scenario.json" "$OUT/daemon"
echo "== planner: cross-entropy search with batch cost requests to hgpd (private network namespace)"
BUILD_DIR="${BUILD_DIR:-build}" OUT="$OUT/planner" scripts/cem_plan.sh "$DATA/D40.hgp" "$DATA/scenario.json"
echo "== arm: simulate, fit, eval, Fig. 6 and a real-time --play against hgpd"
BUILD_DIR="${BUILD_DIR:-build}" scripts/demo_arm.sh "$OUT/arm"
echo "demo finished in ${SECONDS} s after the build; outputs in $OUT"
