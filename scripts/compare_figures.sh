#!/usr/bin/env bash
# The README's comparison figures (the paper's Fig. 4b and 6b) with hgp-train compare: every
# method fitted and evaluated on data seed 1, D15, then drawn against the test trials.
#   docs/img/sliding_mass_D15_compare.png  hgp, GP, MGP, UANN (TS-inf)
#   docs/img/arm_D15_compare.png           hgp and GP, joint 1's position and velocity
#   docs/img/arm_D15_ablations_compare.png hgp, the switching GP and hgp without reset maps,
#                                          joint 1's velocity (the paper's Fig. 6d)
# usage: scripts/compare_figures.sh   (HGP_BIN, WORK_DIR as in the table scripts; FIGURES
#        = "sliding-mass arm ablations" (default) or some of them)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
bin="${HGP_BIN:-$repo/build/bin}"
work="${WORK_DIR:-$repo/build/compare_figures}"
figures="${FIGURES:-sliding-mass arm ablations}"
mkdir -p "$work"
train() { "$bin/hgp-train" "$@" >>"$work/run.log" 2>&1; }
wanted() { [[ " $figures " == *" $1 "* ]]; }

sm="$work/sliding_mass"
if wanted sliding-mass; then
  "$bin/hgp-sim" sliding-mass --out "$sm" --seed 1 >/dev/null
  train fit --data "$sm/D15_train.csv" --out "$sm/D15.hgp" --seed 1 --quiet
  train eval --model "$sm/D15.hgp" --test "$sm/D15_test.csv" --scenario "$sm/scenario.json" --seed 1 --json "$sm/hgp.json"
  for baseline in gp mgp "uann --propagation ts-inf"; do
    name=${baseline%% *}
    # shellcheck disable=SC2086
    train baseline $baseline --data "$sm/D15_train.csv" --test "$sm/D15_test.csv" --scenario "$sm/scenario.json" \
      --seed 1 --json "$sm/$name.json"
  done
  "$bin/hgp-train" compare --test "$sm/D15_test.csv" --json "$sm/hgp.json" --json "$sm/gp.json" --json "$sm/mgp.json" \
    --json "$sm/uann.json" --label hgp --label GP --label MGP --label "UANN (TS-inf)" \
    --plot "$repo/docs/img/sliding_mass_D15_compare.png"
fi

arm="$work/arm"
if wanted arm || wanted ablations; then
  [[ -f "$arm/D15_test.csv" ]] || "$bin/hgp-sim" arm --out "$arm" --seed 1 >/dev/null
  train fit --data "$arm/D15_train.csv" --out "$arm/D15.hgp" --seed 1 --quiet --kmax 4 --inducing 32
  train eval --model "$arm/D15.hgp" --test "$arm/D15_test.csv" --scenario "$arm/scenario.json" --seed 1 --json "$arm/hgp.json"
fi
if wanted arm; then
  train baseline gp --data "$arm/D15_train.csv" --test "$arm/D15_test.csv" --scenario "$arm/scenario.json" --seed 1 \
    --json "$arm/gp.json" --inducing 64
  "$bin/hgp-train" compare --test "$arm/D15_test.csv" --json "$arm/hgp.json" --json "$arm/gp.json" --label hgp --label GP \
    --dims 1,8 --plot "$repo/docs/img/arm_D15_compare.png"
fi
if wanted ablations; then
  train baseline switching-gp --data "$arm/D15_train.csv" --test "$arm/D15_test.csv" --scenario "$arm/scenario.json" \
    --seed 1 --mode-kmax 4 --inducing 32 --json "$arm/switching-gp.json"
  train baseline no-reset --model "$arm/D15.hgp" --test "$arm/D15_test.csv" --scenario "$arm/scenario.json" --seed 1 \
    --json "$arm/no-reset.json"
  "$bin/hgp-train" compare --test "$arm/D15_test.csv" --json "$arm/hgp.json" --json "$arm/switching-gp.json" \
    --json "$arm/no-reset.json" --label hgp --label "switching GP" --label "hgp without reset maps" \
    --dims 8 --plot "$repo/docs/img/arm_D15_ablations_compare.png"
fi
rm -f "$repo"/docs/img/*_compare.png.json  # the figures' data stay in $work
