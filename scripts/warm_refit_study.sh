#!/usr/bin/env bash
# warm_refit_study.sh - refitting in a model-based RL loop: cold against warm-started fits.
#
# The arm's D40 training trials (data seed SEED, default 1) arrive in order, STEP at a time
# (default 5: 5, 10, ..., 40 trials). At each size N: a cold hgp-train fit on the first N
# trials, and a warm one (--warm-start the previous size's warm model; the first is cold),
# both with the README's arm options, each scored by hgp-train eval on D40's test trials.
# Prints a Markdown table (fit wall and CPU seconds, NLL, RMSE, modes; the warm/cold time ratio
# and NLL difference) and writes table.json and warm_refit.png (scripts/plot_warm_refit.py)
# in the work directory. A size whose JSONs exist is not refitted (delete WORK_DIR to start over).
#
# Environment:
#   HGP_BIN   directory of hgp-sim and hgp-train (default: build/bin of this repo)
#   WORK_DIR  where data, models and JSON go (default: build/warm_refit_study)
#   SEED      data, fit and rollout seed (default 1)
#   STEP      trials added per iteration (default 5)
#   FIT_OPTS  options of hgp-train fit (default: --kmax 4 --inducing 32)
#   PLOT      the figure (default: WORK_DIR/warm_refit.png)
#   PYTHON3   interpreter (default /usr/bin/python3)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
case "${1:-}" in
  -h|--help) sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;;
esac
bin="${HGP_BIN:-$repo/build/bin}"
work="${WORK_DIR:-$repo/build/warm_refit_study}"
seed="${SEED:-1}"
step="${STEP:-5}"
fit_opts="${FIT_OPTS:---kmax 4 --inducing 32}"
python="${PYTHON3:-/usr/bin/python3}"
plot="${PLOT:-$work/warm_refit.png}"
for tool in hgp-sim hgp-train; do
  [[ -x "$bin/$tool" ]] || { echo "warm_refit_study.sh: $bin/$tool not found (build first or set HGP_BIN)" >&2; exit 2; }
done
[[ "$step" =~ ^[1-9][0-9]*$ ]] || { echo "warm_refit_study.sh: STEP must be a positive integer" >&2; exit 2; }
mkdir -p "$work"
data="$work/data"
[[ -f "$data/D40_test.csv" ]] || "$bin/hgp-sim" arm --out "$data" --seed "$seed" >"$work/sim.log"

# Runs hgp-train fit, leaving its output in $1.log and its CPU seconds (user + sys) in $1.cpu.
fit() {
  local out=$1; shift
  TIMEFORMAT='%U %S'
  # shellcheck disable=SC2086
  { time "$bin/hgp-train" fit --out "$out.hgp" --seed "$seed" $fit_opts "$@" >"$out.log" 2>&1; } 2>"$out.cpu.tmp"
  awk '{print $1 + $2}' "$out.cpu.tmp" >"$out.cpu"
  rm -f "$out.cpu.tmp"
}
evaluate() {
  "$bin/hgp-train" eval --model "$1.hgp" --test "$data/D40_test.csv" --scenario "$data/scenario.json" \
    --seed "$seed" --json "$1.json" >/dev/null
}

total=$(awk -F, 'NR > 1 && !seen[$1]++ {n++} END {print n}' "$data/D40_train.csv")
previous=""
sizes=()
for ((n = step; n <= total; n += step)); do
  sizes+=("$n")
  subset="$work/train_$n.csv"
  # The first n trials in file order (trial ids as the simulator wrote them).
  awk -F, -v n="$n" 'NR == 1 {print; next} !($1 in seen) {seen[$1] = ++k} seen[$1] <= n' \
    "$data/D40_train.csv" >"$subset"
  echo "N = $n: cold fit, warm fit, eval" >&2
  # A size whose JSONs exist is kept (an interrupted study resumes).
  [[ -f "$work/cold_$n.json" ]] || { fit "$work/cold_$n" --data "$subset"; evaluate "$work/cold_$n"; }
  if [[ ! -f "$work/warm_$n.json" ]]; then
    if [[ -z $previous ]]; then  # nothing to start from: the cold fit itself
      for ext in hgp log cpu json; do cp "$work/cold_$n.$ext" "$work/warm_$n.$ext"; done
    else
      fit "$work/warm_$n" --data "$subset" --warm-start "$previous.hgp"
      evaluate "$work/warm_$n"
    fi
  fi
  previous="$work/warm_$n"
done

"$python" - "$work" "$plot" "$repo/scripts/plot_warm_refit.py" "${sizes[@]}" <<'PY'
import json, re, subprocess, sys
work, plot, plotter, sizes = sys.argv[1], sys.argv[2], sys.argv[3], [int(s) for s in sys.argv[4:]]
def fit_info(prefix):
    log = open(prefix + ".log").read()
    total = float(re.search(r"^times:.* total ([0-9.]+) s", log, re.M).group(1))
    modes = int(re.search(r"^modes (\d+), transitions (\d+)", log, re.M).group(1))
    warm = re.search(r"(\d+) GPs started from the old model", log)
    r = json.load(open(prefix + ".json"))
    return dict(wall=total, cpu=float(open(prefix + ".cpu").read().split()[0]), modes=modes,
                warm_gps=int(warm.group(1)) if warm else 0, nll=r["nll_mean"], rmse=r["rmse"])
rows = []
for n in sizes:
    rows.append(dict(trials=n, cold=fit_info("%s/cold_%d" % (work, n)), warm=fit_info("%s/warm_%d" % (work, n))))
print("| trials | cold fit wall / CPU s | warm fit wall / CPU s | warm / cold CPU | cold NLL / RMSE | warm NLL / RMSE | NLL warm - cold | modes cold / warm | warm GPs |")
print("|---|---|---|---|---|---|---|---|---|")
for r in rows:
    c, w = r["cold"], r["warm"]
    print("| %d | %.1f / %.1f | %.1f / %.1f | %.2f | %.2f / %.4f | %.2f / %.4f | %+.2f | %d / %d | %d |" % (
        r["trials"], c["wall"], c["cpu"], w["wall"], w["cpu"], w["cpu"] / c["cpu"], c["nll"], c["rmse"],
        w["nll"], w["rmse"], w["nll"] - c["nll"], c["modes"], w["modes"], w["warm_gps"]))
json.dump(rows, open(work + "/table.json", "w"), indent=1)
subprocess.check_call([sys.executable, plotter, work + "/table.json", plot])
print("wrote " + plot)
PY
