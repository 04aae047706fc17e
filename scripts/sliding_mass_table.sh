#!/usr/bin/env bash
# sliding_mass_table.sh [N_SEEDS] - the sliding-mass rows of the paper's Table I, reproduced.
#
# For seeds 1..N (default 3): hgp-sim sliding-mass, then for D15 and D40: hgp-train fit + eval
# (ours) and hgp-train baseline gp (GP), each writing its metrics JSON. Data, or a JSON, already
# in the work directory is kept (an interrupted table resumes; delete WORK_DIR to start over). Prints a Markdown table
# of mean +- std over seeds (min..max in brackets) next to the paper's numbers, and writes the
# per-seed numbers as table.json in the work directory.
#
# Environment:
#   HGP_BIN    directory of hgp-sim and hgp-train (default: build/bin of this repo)
#   WORK_DIR   where data, models and JSON go (default: build/sliding_mass_table)
#   FIT_OPTS   extra options of hgp-train fit       (default: none)
#   EVAL_OPTS  extra options of hgp-train eval      (default: none)
#   GP_OPTS    extra options of hgp-train baseline gp (default: none)
#   METHODS    which rows (default: "gp ours"; "ours" alone skips the GP baseline, whose code
#              a runtime or fit change does not touch; "budget" adds ours with a component
#              budget, the same fitted model evaluated with --components $COMPONENTS)
#   COMPONENTS the budget row's component budget (default 8)
#   PYTHON3    interpreter for the aggregation (default /usr/bin/python3)
# Metrics: NLL = mean over test trials and steps of -log p_t(x_t) under the predicted mixture
# (full covariances; the diagonal variant in its own column), RMSE of the highest-weight
# component's mean, and the calibration table: coverage of the 1-, 2- and 3-sigma central
# intervals of each dimension's marginal, CRPS; see hgp-train eval --help.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
seeds="${1:-3}"
bin="${HGP_BIN:-$repo/build/bin}"
work="${WORK_DIR:-$repo/build/sliding_mass_table}"
python="${PYTHON3:-/usr/bin/python3}"
for tool in hgp-sim hgp-train; do
  [[ -x "$bin/$tool" ]] || { echo "sliding_mass_table.sh: $bin/$tool not found (build first or set HGP_BIN)" >&2; exit 2; }
done
mkdir -p "$work"
log="$work/run.log"
: >"$log"

for seed in $(seq 1 "$seeds"); do
  dir="$work/seed$seed"
  [[ -f "$dir/D40_test.csv" && -f "$dir/scenario.json" ]] || "$bin/hgp-sim" sliding-mass --out "$dir" --seed "$seed" >>"$log"
  for set in D15 D40; do
    echo "seed $seed $set: fit, eval, baseline gp" >&2
    fit() {
      # shellcheck disable=SC2086
      "$bin/hgp-train" fit --data "$dir/${set}_train.csv" --out "$dir/$set.hgp" --seed "$seed" --quiet ${FIT_OPTS:-} >>"$log"
    }
    # eval NAME [OPTIONS...]: the fitted model's metrics into ${set}_NAME.json.
    evaluate() {
      local name=$1; shift
      # shellcheck disable=SC2086
      "$bin/hgp-train" eval --model "$dir/$set.hgp" --test "$dir/${set}_test.csv" --scenario "$dir/scenario.json" \
        --seed "$seed" --json "$dir/${set}_$name.json.part" ${EVAL_OPTS:-} "$@" >>"$log"
      mv "$dir/${set}_$name.json.part" "$dir/${set}_$name.json"
    }
    [[ -f "$dir/${set}_ours.json" ]] || { fit; evaluate ours; }
    if [[ " ${METHODS:-gp ours} " == *" budget "* && ! -f "$dir/${set}_budget.json" ]]; then
      [[ -f "$dir/$set.hgp" ]] || fit
      evaluate budget --components "${COMPONENTS:-8}"
    fi
    [[ " ${METHODS:-gp ours} " == *" gp "* ]] || continue
    # shellcheck disable=SC2086
    [[ -f "$dir/${set}_gp.json" ]] || {
      "$bin/hgp-train" baseline gp --data "$dir/${set}_train.csv" --test "$dir/${set}_test.csv" \
        --scenario "$dir/scenario.json" --seed "$seed" --json "$dir/${set}_gp.json.part" ${GP_OPTS:-} >>"$log"
      mv "$dir/${set}_gp.json.part" "$dir/${set}_gp.json"; }
  done
done

"$python" - "$work" "$seeds" "${METHODS:-gp ours}" "${COMPONENTS:-8}" <<'EOF'
import json, math, sys
work, seeds, methods = sys.argv[1], int(sys.argv[2]), sys.argv[3].split()
paper = {("D15", "gp"): ("0.84", "1.77"), ("D15", "ours"): ("-2.32", "0.63"),
         ("D40", "gp"): ("-", "-"), ("D40", "ours"): ("-2.3", "0.76"),
         ("D15", "budget"): ("-", "-"), ("D40", "budget"): ("-", "-")}
names = {"gp": "GP", "ours": "ours (hgp)",
         "budget": "ours (hgp), budget of %s components" % sys.argv[4]}
def stat(values):
    m = sum(values) / len(values)
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return "%.2f ± %.2f [%.2f..%.2f]" % (m, sd, min(values), max(values))
def median(values):
    v = sorted(values)
    return v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2])
rows, cal_rows, dump = [], [], {}
keys = ("nll_mean", "nll_std", "nll_median", "nll_diag_mean", "rmse", "coverage_2sigma", "crps_mean")
for data in ("D15", "D40"):
    for method in [m for m in ("gp", "ours", "budget") if m in methods]:
        runs = [json.load(open("%s/seed%d/%s_%s.json" % (work, s, data, method))) for s in range(1, seeds + 1)]
        key = "%s_%s" % (data, method)
        dump[key] = [{k: r[k] for k in keys} for r in runs]
        for d, r in zip(dump[key], runs):
            d["coverage"] = r["calibration"]["coverage"]
            d["coverage_per_dim"] = r["calibration"]["coverage_per_dim"]
            d["crps_per_dim"] = r["calibration"]["crps_per_dim"]
            floor = r.get("details", {}).get("dpgmm", {}).get("covariance_floor")
            if floor:
                d["nll_mean_without_floor"] = floor["nll_mean_without_floor"]
        rows.append("| %s | %s | %s | %.2f | %s | %s | %s | %s / %s |" % (
            data, names[method], stat([r["nll_mean"] for r in runs]), median([r["nll_mean"] for r in runs]),
            stat([r["nll_std"] for r in runs]),
            stat([r["nll_diag_mean"] for r in runs]), stat([r["rmse"] for r in runs]), *paper[(data, method)]))
        pct = lambda l: stat([100 * r["calibration"]["coverage"][l] for r in runs])
        dim2 = lambda d: "%.1f" % (100 * sum(r["calibration"]["coverage_per_dim"][1][d] for r in runs) / len(runs))
        cal_rows.append("| %s | %s | %s | %s | %s | %s / %s | %s | %s |" % (
            data, names[method], pct(0), pct(1), pct(2), dim2(0), dim2(1),
            stat([r["crps_mean"] for r in runs]), "%.2f" % median([r["nll_median"] for r in runs])))
print("Sliding mass, %d seeds (mean ± std over seeds [min..max]); NLL with full covariances is the headline." % seeds)
print()
print("| data | method | NLL mean | NLL mean, median over seeds | NLL std (over steps, trials) | NLL (diag cov) | RMSE | paper NLL / RMSE |")
print("|---|---|---|---|---|---|---|---|")
print("\n".join(rows))
print()
print("Calibration (per state dim on the mixture's marginal, pooled over dims; coverage in %, nominal 68.3 / 95.4 / 99.7):")
print()
print("| data | method | 1-sigma coverage | 2-sigma coverage | 3-sigma coverage | 2-sigma x0 / x1 (mean) | CRPS | within-run NLL median (median over seeds) |")
print("|---|---|---|---|---|---|---|---|")
print("\n".join(cal_rows))
json.dump(dump, open("%s/table.json" % work, "w"), indent=1)
EOF
