#!/usr/bin/env bash
# arm_table.sh [N_SEEDS] - the arm rows of the paper's Table II, reproduced.
#
# For seeds 1..N (default 3): hgp-sim arm, then for D15 and D40: hgp-train fit + eval (ours) and
# hgp-train baseline gp (the sparse GP baseline), each writing its metrics JSON; fit and
# prediction times are taken from the programs' own timings (wall) and from `time` (CPU).
# Prints a Markdown table of mean ± std over seeds (min..max in brackets) next to the paper's
# numbers, and writes the per-seed numbers as table.json in the work directory. A seed and set
# whose JSONs (and fit timings) are all in the work directory already is kept (an interrupted
# table resumes; delete WORK_DIR to start over).
#
# Environment:
#   HGP_BIN    directory of hgp-sim and hgp-train (default: build/bin of this repo)
#   WORK_DIR   where data, models and JSON go (default: build/arm_table)
#   FIT_OPTS   options of hgp-train fit        (default: --kmax 4 --inducing 32, see docs/ARM_RESULTS.md)
#   EVAL_OPTS  extra options of hgp-train eval (default: none)
#   GP_OPTS    options of hgp-train baseline gp (default: --inducing 64)
#   SETS       which datasets (default: "D15 D40")
#   METHODS    which rows (default: "gp ours"; "ours" alone skips the GP baseline, whose code
#              a runtime or fit change does not touch; "budget" adds ours with a component
#              budget, the same fitted model evaluated with --components $COMPONENTS)
#   COMPONENTS the budget row's component budget (default 8)
#   PYTHON3    interpreter for the aggregation (default /usr/bin/python3)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
seeds="${1:-3}"
bin="${HGP_BIN:-$repo/build/bin}"
work="${WORK_DIR:-$repo/build/arm_table}"
python="${PYTHON3:-/usr/bin/python3}"
fit_opts="${FIT_OPTS:---kmax 4 --inducing 32}"
gp_opts="${GP_OPTS:---inducing 64}"
sets="${SETS:-D15 D40}"
methods="${METHODS:-gp ours}"
for tool in hgp-sim hgp-train; do
  [[ -x "$bin/$tool" ]] || { echo "arm_table.sh: $bin/$tool not found (build first or set HGP_BIN)" >&2; exit 2; }
done
mkdir -p "$work"
log="$work/run.log"
: >"$log"

# Runs a command, appending its output to the log and its CPU seconds (user + sys) to $2.
timed() {
  local cpu_file=$1; shift
  TIMEFORMAT='%U %S'
  { time "$@" >>"$log" 2>&1; } 2>"$cpu_file.tmp"
  awk '{print $1 + $2}' "$cpu_file.tmp" >"$cpu_file"
  rm -f "$cpu_file.tmp"
}

for seed in $(seq 1 "$seeds"); do
  dir="$work/seed$seed"
  [[ -f "$dir/D40_test.csv" ]] || "$bin/hgp-sim" arm --out "$dir" --seed "$seed" >>"$log"
  for set in $sets; do
    done_already=1
    for f in "${set}_ours.json" "${set}_fit.times" "${set}_fit.cpu"; do [[ -f "$dir/$f" ]] || done_already=0; done
    [[ " $methods " != *" budget "* || -f "$dir/${set}_budget.json" ]] || done_already=0
    [[ " $methods " != *" gp "* || -f "$dir/${set}_gp.json" ]] || done_already=0
    [[ $done_already == 0 ]] || continue
    echo "seed $seed $set: fit, then $methods" >&2
    # shellcheck disable=SC2086
    timed "$dir/${set}_fit.cpu" "$bin/hgp-train" fit --data "$dir/${set}_train.csv" --out "$dir/$set.hgp" --seed "$seed" --quiet $fit_opts
    grep "^times:" "$log" | tail -1 >"$dir/${set}_fit.times"
    # shellcheck disable=SC2086
    timed "$dir/${set}_eval.cpu" "$bin/hgp-train" eval --model "$dir/$set.hgp" --test "$dir/${set}_test.csv" \
      --scenario "$dir/scenario.json" --seed "$seed" --json "$dir/${set}_ours.json" ${EVAL_OPTS:-}
    if [[ " $methods " == *" budget "* ]]; then
      # shellcheck disable=SC2086
      timed "$dir/${set}_budget_eval.cpu" "$bin/hgp-train" eval --model "$dir/$set.hgp" --test "$dir/${set}_test.csv" \
        --scenario "$dir/scenario.json" --seed "$seed" --json "$dir/${set}_budget.json" ${EVAL_OPTS:-} \
        --components "${COMPONENTS:-8}"
    fi
    [[ " $methods " == *" gp "* ]] || continue
    # shellcheck disable=SC2086
    timed "$dir/${set}_gp.cpu" "$bin/hgp-train" baseline gp --data "$dir/${set}_train.csv" --test "$dir/${set}_test.csv" \
      --scenario "$dir/scenario.json" --seed "$seed" --json "$dir/${set}_gp.json" $gp_opts
  done
done

"$python" - "$work" "$seeds" "$sets" "$methods" "${COMPONENTS:-8}" <<'PY'
import json, math, re, sys
work, seeds, sets, methods = sys.argv[1], int(sys.argv[2]), sys.argv[3].split(), sys.argv[4].split()
paper = {("D15", "gp"): ("-4.6", "0.25"), ("D15", "ours"): ("-22.7", "0.17"),
         ("D40", "gp"): ("- (did not scale)", "-"), ("D40", "ours"): ("-24", "0.15"),
         ("D15", "budget"): ("-", "-"), ("D40", "budget"): ("-", "-")}
names = {"gp": "GP (sparse VFE)", "ours": "ours (hgp)",
         "budget": "ours (hgp), budget of %s components" % sys.argv[5]}
def stat(values, fmt="%.2f"):
    m = sum(values) / len(values)
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return (fmt + " ± " + fmt + " [" + fmt + ".." + fmt + "]") % (m, sd, min(values), max(values))
def mean(values):
    return sum(values) / len(values) if values else float("nan")
def cpu(path):
    try:
        return float(open(path).read().split()[0])
    except Exception:
        return float("nan")
rows, cal_rows, dump = [], [], {}
for data in sets:
    for method in [m for m in ("gp", "ours", "budget") if m in methods]:
        runs, fit_wall, fit_cpu, pred_wall, modes = [], [], [], [], []
        for s in range(1, seeds + 1):
            d = "%s/seed%d" % (work, s)
            r = json.load(open("%s/%s_%s.json" % (d, data, method)))
            runs.append(r)
            t = r.get("timings", {})
            pred_wall.append(t.get("predict", float("nan")))
            if method in ("ours", "budget"):  # the same fitted model
                line = open("%s/%s_fit.times" % (d, data)).read()
                m = re.search(r"total ([0-9.]+) s", line)
                fit_wall.append(float(m.group(1)) if m else float("nan"))
                fit_cpu.append(cpu("%s/%s_fit.cpu" % (d, data)))
            else:
                fit_wall.append(t.get("train", float("nan")))
                fit_cpu.append(cpu("%s/%s_gp.cpu" % (d, data)))  # train + predict
        key = "%s_%s" % (data, method)
        dump[key] = [dict({k: r.get(k) for k in ("nll_mean", "nll_std", "nll_median", "nll_diag_mean", "rmse",
                                                 "coverage_2sigma", "crps_mean")},
                          fit_seconds=fw, fit_cpu_seconds=fc, predict_seconds=pw)
                     for r, fw, fc, pw in zip(runs, fit_wall, fit_cpu, pred_wall)]
        cpu_note = " (train+predict)" if method == "gp" else ""
        rows.append("| %s | %s | %s | %s | %s | %s | %.1f s / %.1f s CPU%s | %.2f s | %s / %s |" % (
            data, names[method], stat([r["nll_mean"] for r in runs]), stat([r["nll_std"] for r in runs]),
            stat([r["nll_diag_mean"] for r in runs]), stat([r["rmse"] for r in runs], "%.3f"),
            mean(fit_wall), mean(fit_cpu), cpu_note, mean(pred_wall), *paper[(data, method)]))
        if all("calibration" in r for r in runs):
            cal_rows.append("| %s | %s | %s | %s | %s | %s | %s |" % (
                data, names[method], stat([100 * r["calibration"]["coverage"][0] for r in runs], "%.1f"),
                stat([100 * r["calibration"]["coverage"][1] for r in runs], "%.1f"),
                stat([100 * r["calibration"]["coverage"][2] for r in runs], "%.1f"),
                stat([r["crps_mean"] for r in runs], "%.4f"), "%.2f" % sorted(r["nll_mean"] for r in runs)[len(runs) // 2]))
print("Arm (7-DOF, 14-D state), %d seed%s (mean ± std over seeds [min..max]); NLL with full covariances is the headline." % (seeds, "" if seeds == 1 else "s"))
print()
print("| data | method | NLL mean | NLL std (over steps, trials) | NLL (diag cov) | RMSE | fit time (wall / CPU) | predict (wall) | paper NLL / RMSE |")
print("|---|---|---|---|---|---|---|---|---|")
print("\n".join(rows))
if cal_rows:
    print()
    print("Calibration (per state dim on the mixture's marginal, pooled over the 14 dims; coverage in %, nominal 68.3 / 95.4 / 99.7):")
    print()
    print("| data | method | 1-sigma coverage | 2-sigma coverage | 3-sigma coverage | CRPS (mean over dims) | NLL mean, upper median over seeds |")
    print("|---|---|---|---|---|---|---|")
    print("\n".join(cal_rows))
json.dump(dump, open("%s/table.json" % work, "w"), indent=1)
PY
