#!/usr/bin/env bash
# selection_table.sh [N_SEEDS] - `hgp-train fit --select` against the hand-chosen settings.
#
# For seeds 1..N (default 3) and each system of SYSTEMS: the seeded data of
# sliding_mass_table.sh / arm_table.sh (hgp-sim sliding-mass|arm --out DIR --seed S), then per
# data set of SETS: `hgp-train fit --select --scenario S` (no other fit flag; S the scenario of
# the training trials' controller: scenario.json on the sliding mass, train_scenario.json on
# the arm, whose test controller differs) and
# `hgp-train eval` of that model on the test trials, and the same for the hand-chosen
# settings (the README's: fit defaults on the sliding mass, --kmax 4 --inducing 32 on the arm),
# both fits timed (wall from the trainer's report, CPU from `time`). A JSON or model already in
# the work directory is kept, so an interrupted run resumes (delete WORK_DIR to start over).
# Prints per system and set: NLL and RMSE mean ± std over seeds [min..max] of both, the
# per-seed difference selected - hand-chosen, the settings chosen per seed and the fit times;
# writes the per-seed numbers as table.json in the work directory.
#
# Environment:
#   HGP_BIN    directory of hgp-sim and hgp-train (default: build/bin of this repo)
#   WORK_DIR   where data, models and JSON go (default: build/selection_table)
#   SYSTEMS    "sliding-mass arm" (default) or either alone
#   SETS       data sets (default "D15 D40")
#   SEEDS      explicit list of seeds instead of 1..N (e.g. "1 2 3")
#   PYTHON3    interpreter for the aggregation (default /usr/bin/python3)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
n_seeds="${1:-3}"
bin="${HGP_BIN:-$repo/build/bin}"
work="${WORK_DIR:-$repo/build/selection_table}"
python="${PYTHON3:-/usr/bin/python3}"
systems="${SYSTEMS:-sliding-mass arm}"
sets="${SETS:-D15 D40}"
seeds="${SEEDS:-$(seq 1 "$n_seeds")}"
for tool in hgp-sim hgp-train; do
  [[ -x "$bin/$tool" ]] || { echo "selection_table.sh: $bin/$tool not found (build first or set HGP_BIN)" >&2; exit 2; }
done
mkdir -p "$work"
log="$work/run.log"
touch "$log"

# timed CPU_FILE COMMAND...: runs it, its output appended to the log, CPU seconds to CPU_FILE.
timed() {
  local cpu_file=$1; shift
  TIMEFORMAT='%U %S'
  { time "$@" >>"$log" 2>&1; } 2>"$cpu_file.tmp"
  awk '{print $1 + $2}' "$cpu_file.tmp" >"$cpu_file"
  rm -f "$cpu_file.tmp"
}

for system in $systems; do
  case $system in
    # The scenario the training trials were recorded under: the sliding mass's one controller;
    # the arm's training controller (P gains x1), not its test controller (x0.9).
    sliding-mass) hand_opts="" select_scenario=scenario.json ;;
    arm) hand_opts="--kmax 4 --inducing 32" select_scenario=train_scenario.json ;;
    *) echo "selection_table.sh: unknown system '$system'" >&2; exit 2 ;;
  esac
  for seed in $seeds; do
    dir="$work/$system/seed$seed"
    [[ -f "$dir/D40_test.csv" && -f "$dir/$select_scenario" ]] || "$bin/hgp-sim" "$system" --out "$dir" --seed "$seed" >>"$log"
    for set in $sets; do
      for variant in selected hand; do
        model="$dir/${set}_$variant.hgp"
        [[ -f "$dir/${set}_$variant.json" ]] && continue
        echo "$system seed $seed $set: fit ($variant), eval" >&2
        if [[ $variant == selected ]]; then
          opts="--select --scenario $dir/$select_scenario"
        else
          opts="$hand_opts"
        fi
        # shellcheck disable=SC2086
        timed "$dir/${set}_$variant.cpu" "$bin/hgp-train" fit --data "$dir/${set}_train.csv" --out "$model" \
          --seed "$seed" --quiet $opts
        grep "^times:" "$log" | tail -1 >"$dir/${set}_$variant.times"
        if [[ $variant == selected ]]; then
          grep "^fit time:\|^chosen:" "$log" | tail -2 >>"$dir/${set}_$variant.times"
          "$bin/hgp-train" inspect "$model" | grep -o "selection: .*" >"$dir/${set}_selection.txt"
        fi
        "$bin/hgp-train" eval --model "$model" --test "$dir/${set}_test.csv" --scenario "$dir/scenario.json" \
          --seed "$seed" --json "$dir/${set}_$variant.json.part" >>"$log"
        mv "$dir/${set}_$variant.json.part" "$dir/${set}_$variant.json"
      done
    done
  done
done

"$python" - "$work" "$systems" "$sets" "$seeds" <<'PY'
import json, math, os, re, sys
work, systems, sets, seeds = sys.argv[1], sys.argv[2].split(), sys.argv[3].split(), [int(s) for s in sys.argv[4].split()]
def stat(v, fmt="%.2f"):
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0
    return (fmt + " ± " + fmt + " [" + fmt + ".." + fmt + "]") % (m, sd, min(v), max(v))
def wall(path, variant):
    text = open(path).read()
    if variant == "selected":  # the search and the final fit
        return float(re.search(r"fit time: selection [\d.]+ s \+ final fit [\d.]+ s = ([\d.]+) s", text).group(1))
    return float(re.search(r"total ([\d.]+) s", text).group(1))
dump = {}
print("| system | data | seeds | hand-chosen NLL / RMSE | --select NLL / RMSE | NLL select - hand, per seed | chosen (kmax/inducing) per seed | fit wall / CPU s, hand -> select (median) |")
print("|---|---|---|---|---|---|---|---|")
for system in systems:
    for data in sets:
        rows = []
        for s in seeds:
            d = "%s/%s/seed%d" % (work, system, s)
            if not all(os.path.exists("%s/%s_%s.json" % (d, data, v)) for v in ("hand", "selected")):
                continue
            r = {"seed": s}
            for v in ("hand", "selected"):
                j = json.load(open("%s/%s_%s.json" % (d, data, v)))
                r[v] = {"nll": j["nll_mean"], "rmse": j["rmse"], "wall": wall("%s/%s_%s.times" % (d, data, v), v),
                        "cpu": float(open("%s/%s_%s.cpu" % (d, data, v)).read())}
            chosen = re.search(r"chosen kmax (\d+) inducing (\d+)", open("%s/%s_selection.txt" % (d, data)).read())
            r["chosen"] = "%s/%s" % chosen.groups()
            r["selection"] = open("%s/%s_selection.txt" % (d, data)).read().strip()
            rows.append(r)
        if not rows:
            continue
        dump["%s_%s" % (system, data)] = rows
        med = lambda v: sorted(v)[len(v) // 2]
        print("| %s | %s | %d (%s) | %s / %s | %s / %s | %s | %s | %.1f / %.1f -> %.1f / %.1f |" % (
            system, data, len(rows), ",".join(str(r["seed"]) for r in rows),
            stat([r["hand"]["nll"] for r in rows]), stat([r["hand"]["rmse"] for r in rows], "%.3f"),
            stat([r["selected"]["nll"] for r in rows]), stat([r["selected"]["rmse"] for r in rows], "%.3f"),
            " ".join("%+.2f" % (r["selected"]["nll"] - r["hand"]["nll"]) for r in rows),
            " ".join(r["chosen"] for r in rows),
            med([r["hand"]["wall"] for r in rows]), med([r["hand"]["cpu"] for r in rows]),
            med([r["selected"]["wall"] for r in rows]), med([r["selected"]["cpu"] for r in rows])))
json.dump(dump, open("%s/table.json" % work, "w"), indent=1)
PY
