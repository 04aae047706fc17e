#!/usr/bin/env bash
# degradation_study.sh [N_SEEDS] - what each of hgpd's degradation levels costs in accuracy.
#
# hgpd meets a deadline by degrading a rollout (daemon/src/admission.hpp): fewer guard
# samples, then the GP variance at the UT centre only, then fewer mixture components. This
# scores every level with `hgp-train eval` on the arm Table II models and data of
# scripts/arm_table.sh (seeds 1..N, D15 and D40, models fitted there) and prints NLL / RMSE
# mean ± std over seeds and the rollout time per level, next to the evaluation default.
# The last levels are paced replies: hgpd's full request given a fraction of the time it
# takes (measured on the same model just before), pacing from the step where it falls
# behind (eval --deadline-ms --pace-min-mc-samples); their timing decides that step, so
# those rows vary from run to run and the table gives the steps.
#
# Environment:
#   HGP_BIN    directory of hgp-train (default: build/bin of this repo)
#   WORK_DIR   arm_table.sh's work directory with seedS/{D15,D40}.hgp (default build/arm_table)
#   SETS       datasets (default "D15 D40")
#   PYTHON3    interpreter for the aggregation (default /usr/bin/python3)
#   PACED      0 leaves out the paced levels (their deadlines need a machine whose speed holds
#              still for a few seconds; the other levels are deterministic)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
case "${1:-}" in -h|--help) sed -n '2,14p' "$0"; exit 0 ;; esac
seeds="${1:-10}"
[[ "$seeds" =~ ^[1-9][0-9]*$ ]] || { echo "degradation_study.sh: N_SEEDS must be a positive integer, got '$seeds'" >&2; exit 2; }
bin="${HGP_BIN:-$repo/build/bin}"
work="${WORK_DIR:-$repo/build/arm_table}"
sets="${SETS:-D15 D40}"
python="${PYTHON3:-/usr/bin/python3}"
[[ -x "$bin/hgp-train" ]] || { echo "degradation_study.sh: $bin/hgp-train not found (build first or set HGP_BIN)" >&2; exit 2; }

# name|eval options: the evaluation default, hgpd's full request, then hgpd's ladder.
levels=(
  "eval default (2000 samples)|--mc-samples 2000"
  "hgpd full (256 samples)|--mc-samples 256"
  "128 samples|--mc-samples 128"
  "64 samples|--mc-samples 64"
  "32 samples|--mc-samples 32"
  "32 samples, centre variance|--mc-samples 32 --centre-variance"
  "32 samples, centre variance, 2 components|--mc-samples 32 --centre-variance --max-components 2"
  "32 samples, centre variance, 1 component|--mc-samples 32 --centre-variance --max-components 1"
  "hgpd full, paced to 1/2 its time|--mc-samples 256 --pace-min-mc-samples 32 @0.5"
  "hgpd full, paced to 1/3 its time|--mc-samples 256 --pace-min-mc-samples 32 @0.333"
)
if [[ "${PACED:-1}" == 0 ]]; then
  kept=()
  for level in "${levels[@]}"; do [[ "$level" == *@* ]] || kept+=("$level"); done
  levels=("${kept[@]}")
fi
out="$work/degradation"
mkdir -p "$out"
for seed in $(seq 1 "$seeds"); do
  for set in $sets; do
    model="$work/seed$seed/$set.hgp"
    [[ -f "$model" ]] || { echo "degradation_study.sh: $model missing (run scripts/arm_table.sh $seeds first)" >&2; exit 2; }
    for i in "${!levels[@]}"; do
      opts="${levels[$i]#*|}"
      json="$out/seed${seed}_${set}_level$i.json"
      [[ -f "$json" ]] && continue
      eval_args=(--model "$model" --test "$work/seed$seed/${set}_test.csv"
        --scenario "$work/seed$seed/scenario.json" --seed "$seed")
      if [[ "$opts" != *@* ]]; then
        # shellcheck disable=SC2086
        "$bin/hgp-train" eval "${eval_args[@]}" --json "$json" $opts >/dev/null
        continue
      fi
      # A paced level: the deadline is a fraction of the full request's rollout time, the
      # median of 3 measured just before (this machine's speed varies 2x within minutes).
      # A rollout that still misses it (a stall) is an error of eval: up to 3 tries.
      fraction="${opts##*@}"
      for k in 1 2 3; do
        "$bin/hgp-train" eval "${eval_args[@]}" --mc-samples 256 --json "$out/full_time_$k.json" >/dev/null
      done
      deadline_ms=$("$python" -c 'import json,sys
t = sorted(json.load(open(p))["timings"]["predict"] for p in sys.argv[2:])
print("%.3f" % (t[1] * 1000 * float(sys.argv[1])))' "$fraction" "$out"/full_time_{1,2,3}.json)
      ok=0
      for k in 1 2 3; do
        # shellcheck disable=SC2086
        if "$bin/hgp-train" eval "${eval_args[@]}" --json "$json" ${opts%@*} --deadline-ms "$deadline_ms" \
          >/dev/null 2>"$out/paced.err"; then ok=1; break; fi
        echo "seed $seed $set, ${levels[$i]%%|*}: $(cat "$out/paced.err") (try $k)" >&2
      done
      [[ $ok == 1 ]] || { echo "degradation_study.sh: paced level failed 3 times" >&2; exit 1; }
    done
    echo "seed $seed $set: ${#levels[@]} levels scored" >&2
  done
done

"$python" - "$out" "$seeds" "$sets" "${levels[@]}" <<'PY'
import json, math, sys
out, seeds, sets = sys.argv[1], int(sys.argv[2]), sys.argv[3].split()
levels = [arg.split("|")[0] for arg in sys.argv[4:]]
def stat(v, fmt):
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0
    return (fmt + " ± " + fmt) % (m, sd)
print("| data | level | NLL (full cov) | NLL (diag) | RMSE | rollout s (median) | paced from step (median, min..max) |")
print("|---|---|---|---|---|---|---|")
for data in sets:
    for i, name in enumerate(levels):
        runs = [json.load(open("%s/seed%d_%s_level%d.json" % (out, s, data, i))) for s in range(1, seeds + 1)]
        t = sorted(r["timings"]["predict"] for r in runs)
        paced = "-"
        if runs[0]["details"].get("pace_min_mc_samples", 0) > 0:
            steps = sorted(x["paced_at_step"] for r in runs for x in r["details"]["rollouts"])
            on = [k for k in steps if k > 0]
            paced = "%d of %d paced" % (len(on), len(steps))
            if on:
                paced += ": %d (%d..%d)" % (on[len(on) // 2], on[0], on[-1])
        print("| %s | %s | %s | %s | %s | %.4f | %s |" % (data, name, stat([r["nll_mean"] for r in runs], "%.2f"),
              stat([r["nll_diag_mean"] for r in runs], "%.2f"), stat([r["rmse"] for r in runs], "%.4f"), t[len(t) // 2],
              paced))
PY
